//! The run loop: build the world from a scene, step it, trace it, report.

use crate::arena::Arena;
use crate::build::{self, Built};
use crate::probe::{self, Probe, ProbeOptions};
use crate::progress::Progress;
use crate::scene::Scene;
use crate::threads::Threads;
use crate::trace::Trace;
use serde::Serialize;
use std::path::PathBuf;
use std::time::Instant;

/// How long to run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Length {
    /// A number of steps.
    Steps(u64),
    /// A simulated duration, s.
    Duration(f64),
}

/// Options of `sionne run`.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// Steps or duration (None: the scene's `run.steps`/`run.duration`).
    pub length: Option<Length>,
    /// Worker threads.
    pub threads: usize,
    /// CSV trace file.
    pub trace: Option<PathBuf>,
    /// Trace every K steps.
    pub trace_every: u64,
    /// Show a progress bar (only on a terminal).
    pub progress: bool,
    /// Write the force-chain section in front of the pylon here at the end (pylon
    /// scenes only).
    pub force_chains: Option<PathBuf>,
}

/// The result of a run (the `--summary` JSON; see the README for the fields).
#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    /// Where the scene came from.
    pub scene: String,
    /// Particles.
    pub particles: usize,
    /// Steps taken.
    pub steps: u64,
    /// Time step, s.
    pub dt_s: f64,
    /// Critical time step, s.
    pub dt_crit_s: f64,
    /// Simulated time at the end, s.
    pub time_s: f64,
    /// Worker threads.
    pub threads: usize,
    /// Floating-point precision of the kernel build.
    pub precision: &'static str,
    /// Wall-clock time of the stepping loop (setup excluded), s.
    pub wall_s: f64,
    /// Particles × steps / wall_s.
    pub particle_steps_per_s: f64,
    /// Neighbour-list rebuilds.
    pub rebuilds: u64,
    /// Translational kinetic energy at the end, J.
    pub ke_translational_j: f64,
    /// Rotational kinetic energy at the end, J.
    pub ke_rotational_j: f64,
    /// Touching pairs at the end (particle–particle plus particle–wall).
    pub contacts: u32,
    /// Largest overlap ratio at the end.
    pub max_overlap_ratio: f64,
    /// Live parallel bonds at the end.
    pub bonds: u32,
    /// Bonds broken during the run (including the priming evaluation).
    pub bonds_broken: u64,
    /// Bonds formed during the run (the initial contacts of a cohesive packing included).
    pub bonds_formed: u64,
    /// FNV-1a over the bits of every position and velocity, in id order (hex).
    pub state_hash: String,
    /// Why the run stopped early, if it did.
    pub error: Option<String>,
    /// The pylon scene's results (sensors, Fr, Bo, …), for a pylon scene.
    #[serde(flatten)]
    pub pylon: Option<crate::pylon::flow::PylonReport>,
}

impl Summary {
    /// The summary of a run of step `dt` (s) that ended with `world` after `wall_s` s of
    /// stepping: `stats` of the last step, `rebuilds` list builds, `error` if it stopped.
    #[allow(clippy::too_many_arguments)]
    #[must_use]
    pub fn of(
        scene: &Scene,
        world: &sionne_kernel::World<'_>,
        params: &sionne_kernel::Params,
        dt: f64,
        threads: &Threads,
        stats: &sionne_kernel::StepStats,
        rebuilds: u64,
        wall_s: f64,
        error: Option<String>,
    ) -> Summary {
        let (ke_t, ke_r) = world.kinetic_energy();
        let done = world.step_count();
        Summary {
            scene: scene.origin.clone(),
            particles: world.len(),
            steps: done,
            dt_s: dt,
            dt_crit_s: world.critical_step(params),
            time_s: done as f64 * dt,
            threads: threads.threads(),
            precision: precision(),
            wall_s,
            particle_steps_per_s: if wall_s > 0.0 {
                world.len() as f64 * done as f64 / wall_s
            } else {
                0.0
            },
            rebuilds,
            ke_translational_j: ke_t,
            ke_rotational_j: ke_r,
            contacts: stats.contacts + stats.wall_contacts,
            max_overlap_ratio: f64::from(stats.max_overlap_ratio),
            bonds: stats.bonds,
            bonds_broken: world.bond_totals().0,
            bonds_formed: world.bond_totals().1,
            state_hash: format!("{:016x}", world.state_hash()),
            error,
            pylon: None,
        }
    }
}

/// Run a scene. On a kernel error the summary is still returned (with `error` set) so that
/// the caller can write it; the trace keeps every row written before.
pub fn run(scene: &Scene, opts: &RunOptions) -> Result<Summary, String> {
    run_with(scene, opts, None)
}

/// [`run`] with telemetry (publish, record): samples at step 0 and every
/// `sample_every` steps; Ctrl-C then stops the run cleanly (`error` says so) and the
/// recording is finished.
pub fn run_with(
    scene: &Scene,
    opts: &RunOptions,
    telemetry: Option<&ProbeOptions>,
) -> Result<Summary, String> {
    if let Some(ps) = &scene.pylon {
        return crate::pylon::flow::run(scene, ps, opts, telemetry);
    }
    let particles = crate::packing::load_particles(scene).map_err(|e| e.to_string())?;
    let Built {
        params,
        spheres,
        capacity,
    } = build::build(scene, &particles)?;
    let threads = Threads::new(opts.threads)?;
    let mut arena = Arena::new(capacity);
    let mut world = arena.world().map_err(|e| e.to_string())?;
    for s in spheres {
        world
            .spawn(s)
            .map_err(|e| format!("{}: {e}", scene.origin))?;
    }
    let dt = scene.run.dt;
    let steps = match opts.length.or(scene_length(scene)) {
        Some(Length::Steps(n)) => n,
        Some(Length::Duration(t)) => (t / dt).round() as u64,
        None => {
            return Err(format!(
                "{}: no run length: give --steps or --duration, or set run.steps",
                scene.origin
            ))
        }
    };
    let mut trace = opts.trace.as_deref().map(Trace::create).transpose()?;
    let mut error = None;
    let mut stats = match world.prime(&params, &threads) {
        Ok(s) => s,
        Err(e) => {
            error = Some(build::explain(scene, world.len(), &e));
            sionne_kernel::StepStats::default()
        }
    };
    if let Some(t) = trace.as_mut() {
        t.row(&world, &stats, scene.run.dt)?;
    }
    let steps = if error.is_some() { 0 } else { steps };
    let mut probe = match telemetry {
        Some(o) => Some(Probe::open(o, &probe::run_info(scene), params.domain, dt)?),
        None => None,
    };
    if let Some(p) = probe.as_mut() {
        p.observe(&world, &stats)?;
    }

    let every = opts.trace_every.max(1);
    let mut progress = Progress::new(steps, opts.progress);
    let mut rebuilds = 1u64;
    let start = Instant::now();
    for _ in 0..steps {
        match world.step(&params, &threads) {
            Ok(s) => {
                stats = s;
                rebuilds += u64::from(s.rebuilt);
            }
            Err(e) => {
                error = Some(build::explain(scene, world.len(), &e));
                break;
            }
        }
        let step = world.step_count();
        if let Some(p) = probe.as_mut() {
            p.observe(&world, &stats)?;
            if crate::interrupt::requested() {
                error = Some(format!(
                    "{}: interrupted (Ctrl-C) at step {step}",
                    scene.origin
                ));
                break;
            }
        }
        if step % every == 0 {
            if let Some(t) = trace.as_mut() {
                t.row(&world, &stats, scene.run.dt)?;
            }
        }
        progress.set(step);
    }
    let wall_s = start.elapsed().as_secs_f64();
    progress.finish();
    if let Some(t) = trace.as_mut() {
        t.flush()?;
    }
    if let Some(p) = probe {
        p.finish()?;
    }
    Ok(Summary::of(
        scene, &world, &params, dt, &threads, &stats, rebuilds, wall_s, error,
    ))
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
