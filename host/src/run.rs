//! A run: build the world from a scene and drive it ([`crate::driver`]) with its
//! outputs; a pylon scene is a scenario of its own ([`crate::pylon::flow`]).

use crate::arena::{Room, Stage};
use crate::build::{self, Built};
use crate::driver::{self, Scenario};
use crate::error::Error;
use crate::output::set::{Outputs, TelemetrySetup};
use crate::probe::{self, ProbeOptions};
use crate::scene::Scene;
use crate::scene_file::LoadedScene;
use crate::threads::Threads;
use sionne_kernel::{Params, World};

pub use crate::driver::{Length, RunOptions};
pub use crate::output::summary::Summary;

/// A scene without instruments: a kernel stop is explained in terms of the scene's keys.
struct Plain<'a> {
    scene: &'a Scene,
}

impl Scenario for Plain<'_> {
    fn explain(&self, err: &sionne_kernel::Error, world: &World<'_>, _: &Params, _: f64) -> String {
        build::explain(self.scene, world.len(), err)
    }

    fn phase(&self) -> &'static str {
        "run"
    }
}

/// Run a scene. On a kernel stop, a signal or an output's failure the summary is still
/// returned (with `error` and `stop` set) so that the caller can write it; the trace
/// keeps every row written before.
///
/// # Errors
///
/// One line for a scene that cannot run (before any step).
pub fn run(scene: &LoadedScene, opts: &RunOptions) -> Result<Summary, Error> {
    run_with(scene, opts, None)
}

/// [`run`] with telemetry (publish, record): samples at step 0 and every
/// `sample_every` steps.
///
/// # Errors
///
/// As [`run`], and telemetry that cannot be opened.
pub fn run_with(
    scene: &LoadedScene,
    opts: &RunOptions,
    telemetry: Option<&ProbeOptions>,
) -> Result<Summary, Error> {
    crate::interrupt::install()?;
    match scene {
        LoadedScene::Plain(scene) => run_plain(scene, opts, telemetry),
        LoadedScene::Pylon(scene, ps) => crate::pylon::flow::run(scene, ps, opts, telemetry),
    }
}

fn run_plain(
    scene: &Scene,
    opts: &RunOptions,
    telemetry: Option<&ProbeOptions>,
) -> Result<Summary, Error> {
    let particles = crate::packing::load_particles(scene)?;
    let Built {
        params,
        spheres,
        capacity,
    } = build::build(scene, &particles)?;
    let threads = Threads::new(opts.threads)?;
    let particles = spheres.len();
    let mut stage = Stage::new(capacity, Room::new(scene, particles)).map_err(|e| e.to_string())?;
    stage
        .with_world(|world| {
            spheres
                .into_iter()
                .try_for_each(|s| world.spawn(s).map(drop))
        })
        .and_then(|spawned| spawned)
        .map_err(|e| format!("{}: {e}", scene.origin))?;
    let dt = scene.run.dt;
    let steps = match opts.length.or(scene_length(scene)) {
        Some(Length::Steps(n)) => n,
        Some(Length::Duration(t)) => (t / dt).round() as u64,
        None => {
            return Err(format!(
                "{}: no run length: give --steps or --duration, or set run.steps",
                scene.origin
            )
            .into())
        }
    };
    let setup = telemetry.map(|options| TelemetrySetup {
        options,
        info: probe::run_info(scene),
        domain: params.domain,
        instruments: false,
    });
    let mut outputs = Outputs::open(opts, steps, dt, setup);
    let outcome = driver::drive(
        &mut stage,
        &params,
        dt,
        &threads,
        steps,
        &mut Plain { scene },
        &mut outputs.list(None::<&mut dyn driver::Output>),
        &scene.origin,
    );
    let summary = stage
        .with_world(|world| Summary::of(&scene.origin, world, &params, dt, &threads, &outcome));
    Ok(summary.map_err(|e| format!("{}: {e}", scene.origin))?)
}

fn scene_length(scene: &Scene) -> Option<Length> {
    scene
        .run
        .steps
        .map(Length::Steps)
        .or(scene.run.duration.map(Length::Duration))
}

/// The kernel build's arithmetic: `f32`, `f64` or `f32-approx` (micromath square roots).
pub fn precision() -> &'static str {
    sionne_kernel::math::PRECISION
}
