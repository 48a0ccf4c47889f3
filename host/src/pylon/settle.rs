//! The initial state: a polydisperse packing generated from a seed (jittered lattice,
//! radii from the truncated normal), settled under gravity (with a drag, so that it
//! arrives at rest rather than by impact) in a periodic tile of about 2 m a side,
//! cohesionless, cut to the flow height, then repeated over the flow's footprint — the
//! tile is periodic, so the copies join seamlessly — and cut around the pylon and, in
//! walls mode, at the end walls (particles closer to them than their radius are
//! removed). The settled tile depends on neither the flow velocity, the cohesion, the
//! mode nor the pylon, so it is cached under a key of everything it does depend on and a
//! sweep settles once per packing.

use super::{geometry, PylonScene};
use crate::arena::{Room, Stage};
use crate::driver::{self, Scenario, Stop};
use crate::output::summary::Summary;
use crate::packing;
use crate::progress::Progress;
use crate::scene::{ParticleInit, Scene};
use crate::threads::Threads;
use sionne_kernel::{heapless, Fnv1a, Params, Real, Sphere, World};
use std::path::PathBuf;
use std::time::Instant;

/// How the settling ended: the packing, or a signal stopped it (the summary of the
/// settling world, with `error` naming the signal).
pub enum Settling {
    /// Settled (or read from the cache).
    Done(Settled),
    /// A signal stopped it.
    Interrupted(Box<crate::output::summary::Summary>),
}

/// A settled packing and where it came from.
pub struct Settled {
    /// Particles at rest, cut to the flow height.
    pub particles: Vec<ParticleInit>,
    /// The cache file, when the scene has a cache folder.
    pub cache_file: Option<PathBuf>,
    /// Whether it was read from the cache.
    pub from_cache: bool,
    /// Particles generated before settling.
    pub generated: usize,
    /// Wall-clock time of the settling, s (0 from the cache).
    pub wall_s: f64,
    /// Mean particle speed at the end of the settling, m/s (0 from the cache, where
    /// the velocities are not kept).
    pub mean_speed: f64,
}

/// Generate and settle (or read from the cache) the packing of a pylon scene.
/// Why the settled packing cannot be had; one line naming the scene and the key.
#[derive(Debug)]
pub enum SettleError {
    /// The generator's particles, or a cached packing, refused.
    Packing(crate::scene::SceneError),
    /// The `[particles] cache` folder or file cannot be written.
    Cache {
        /// The scene.
        origin: String,
        /// The folder or file.
        path: PathBuf,
        /// The system's error.
        source: std::io::Error,
    },
    /// The settling's storage cannot be laid out (the kernel's message).
    Storage(sionne_kernel::Error),
    /// The kernel refused a particle or stopped the settling: its explanation, naming the
    /// scene key that fixes it.
    Kernel(String),
    /// The packing settled below the flow height.
    TooFewParticles {
        /// The scene.
        origin: String,
        /// The packing's top, m.
        top_m: f64,
        /// The flow height, m.
        height_m: f64,
        /// The `[particles] fill` it was generated with.
        fill: f64,
    },
}

impl std::fmt::Display for SettleError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SettleError::Packing(e) => e.fmt(f),
            SettleError::Cache {
                origin,
                path,
                source,
            } => write!(
                f,
                "{origin}: [particles] cache {}: {source}",
                path.display()
            ),
            SettleError::Storage(e) => e.fmt(f),
            SettleError::Kernel(line) => f.write_str(line),
            SettleError::TooFewParticles {
                origin,
                top_m,
                height_m,
                fill,
            } => write!(
                f,
                "{origin}: settling: the packing settled to {top_m:.3} m, below the flow height \
                 {height_m} m: the generator made too few particles; raise [particles] fill \
                 (now {fill}) to {:.2} or more",
                (fill * height_m / top_m * 1.05 * 100.0).ceil() / 100.0
            ),
        }
    }
}

impl std::error::Error for SettleError {}

impl From<SettleError> for crate::error::Error {
    fn from(e: SettleError) -> Self {
        crate::error::Error::Layer(Box::new(e))
    }
}

impl From<crate::scene::SceneError> for SettleError {
    fn from(e: crate::scene::SceneError) -> Self {
        SettleError::Packing(e)
    }
}

/// `params` are the cohesionless step parameters of the settling (walls at rest).
///
/// # Errors
///
/// [`SettleError`]: generator, kernel or cache-file errors.
pub fn settled_packing(
    scene: &Scene,
    ps: &PylonScene,
    params: &Params,
    threads: &Threads,
    progress: bool,
) -> Result<Settling, SettleError> {
    let generated = generate(scene, ps)?;
    let place = |tile: &[ParticleInit]| place(ps, tile);
    let cache_file = ps
        .grains
        .cache
        .as_ref()
        .map(|dir| dir.join(format!("settled-{:016x}.data", cache_key(ps, params))));
    if let Some(path) = cache_file.as_ref().filter(|p| p.is_file()) {
        let tile = packing::read_packing_file(path)?;
        return Ok(Settling::Done(Settled {
            particles: place(&tile),
            cache_file,
            from_cache: true,
            generated: generated.len(),
            wall_s: 0.0,
            mean_speed: 0.0,
        }));
    }
    let start = Instant::now();
    let (settled, mean_speed) = match settle(scene, ps, params, threads, progress, &generated)? {
        Ok(done) => done,
        Err(summary) => return Ok(Settling::Interrupted(summary)),
    };
    let wall_s = start.elapsed().as_secs_f64();
    if let Some(path) = &cache_file {
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir).map_err(|source| SettleError::Cache {
                origin: scene.origin.clone(),
                path: dir.to_owned(),
                source,
            })?;
        }
        // Write to a temporary name first: a sweep running cases in parallel never reads
        // a half-written packing.
        let tmp = path.with_extension(format!("tmp{}", std::process::id()));
        let domain = crate::scene::DomainSpec {
            periodic: [false; 3],
            ..scene.domain.clone()
        };
        packing::write_lammps_data(&tmp, &domain, &settled)
            .and_then(|()| std::fs::rename(&tmp, path))
            .map_err(|source| SettleError::Cache {
                origin: scene.origin.clone(),
                path: path.clone(),
                source,
            })?;
    }
    Ok(Settling::Done(Settled {
        particles: place(&settled),
        cache_file,
        from_cache: false,
        generated: generated.len(),
        wall_s,
        mean_speed,
    }))
}

/// The settled particles and their mean speed (m/s), or the summary of a settling that a
/// signal stopped.
type Settle = Result<(Vec<ParticleInit>, f64), Box<Summary>>;

/// The settling as a scenario of the run loop: no instruments; a kernel stop is an
/// error of the settling.
struct SettleScenario<'a> {
    scene: &'a Scene,
    pylon: &'a PylonScene,
}

impl Scenario for SettleScenario<'_> {
    fn explain(
        &self,
        err: &sionne_kernel::Error,
        _: &World<'_>,
        params: &Params,
        _: f64,
    ) -> String {
        super::limits::explain_setup(err, self.scene, self.pylon, params, true)
    }

    fn phase(&self) -> &'static str {
        "settling"
    }
}

/// The generator's particles for one tile.
fn generate(scene: &Scene, ps: &PylonScene) -> Result<Vec<ParticleInit>, SettleError> {
    let mut particles = packing::load_particles(scene)?;
    for p in &mut particles {
        p.density = Some(ps.grains.density);
    }
    Ok(particles)
}

/// The settled tile repeated over the flow's footprint, without the particles that
/// would touch the pylon or (walls mode) the end walls.
#[must_use]
pub fn place(ps: &PylonScene, tile: &[ParticleInit]) -> Vec<ParticleInit> {
    let t = geometry::tile(ps);
    let walls = ps.flow.mode == super::Mode::Walls;
    let mut out = Vec::with_capacity(tile.len() * t.n[0] * t.n[1]);
    for i in 0..t.n[0] {
        for j in 0..t.n[1] {
            for p in tile {
                let x = p.position[0].rem_euclid(t.size[0]) + i as f64 * t.size[0];
                let y = p.position[1].rem_euclid(t.size[1]) + j as f64 * t.size[1];
                let r = p.radius;
                if walls && (x < r || x > ps.flow.length - r) {
                    continue;
                }
                if geometry::distance_to_pylon(ps, [x, y]) < r {
                    continue;
                }
                out.push(ParticleInit {
                    position: [x, y, p.position[2]],
                    ..*p
                });
            }
        }
    }
    out
}

/// Settle under gravity for the scene's settling time, then cut to the flow height:
/// a particle stays when its centre lies at most one mean radius below the surface h,
/// i.e. z ≤ h − r̄.
fn settle(
    scene: &Scene,
    ps: &PylonScene,
    params: &Params,
    threads: &Threads,
    progress: bool,
    generated: &[ParticleInit],
) -> Result<Settle, SettleError> {
    let n = generated.len();
    // The settling is cohesionless.
    let walls = params.walls.len();
    let mut capacity = crate::build::first_guess(n, walls, scene.run.skin_ratio, false, 0);
    capacity.cells = capacity.cells.max(cell_count(params, ps.grains.radius_max));
    let mut stage =
        Stage::new(capacity, Room::new(scene, generated.len())).map_err(SettleError::Storage)?;
    let mut world = stage.world().map_err(SettleError::Storage)?;
    for p in generated {
        world
            .spawn(Sphere {
                position: p.position.map(|c| c as Real),
                velocity: [0.0; 3],
                omega: [0.0; 3],
                radius: p.radius as Real,
                density: ps.grains.density as Real,
                fixed: false,
            })
            .map_err(|e| {
                SettleError::Kernel(super::limits::explain_setup(&e, scene, ps, params, true))
            })?;
    }
    let parked = world.park();
    stage.park(parked);
    let steps = (ps.flow.settle_time / f64::from(params.dt)).ceil() as u64;
    let mut bar = Progress::new(steps, progress);
    let dt = f64::from(params.dt);
    let outcome = driver::drive(
        &mut stage,
        params,
        dt,
        threads,
        steps,
        &mut SettleScenario { scene, pylon: ps },
        &mut [&mut bar],
        &scene.origin,
    );
    let world = stage.world().map_err(SettleError::Storage)?;
    match &outcome.stopped {
        None => {}
        Some((Stop::Signal, _)) => {
            let summary = Summary::of(&scene.origin, &world, params, dt, threads, &outcome);
            return Ok(Err(Box::new(summary)));
        }
        Some((_, line)) => return Err(SettleError::Kernel(line.clone())),
    }
    let speeds: f64 = (0..world.len())
        .filter_map(|id| world.velocity(id))
        .map(|v| {
            let v = v.map(f64::from);
            (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
        })
        .sum();
    let mean_speed = speeds / world.len().max(1) as f64;
    let cut = ps.flow.height - ps.grains.radius_mean;
    let mut out = Vec::with_capacity(generated.len());
    for id in 0..world.len() {
        let (Some(x), Some(r)) = (world.position(id), world.radius(id)) else {
            continue;
        };
        let position = x.map(f64::from);
        if position[2] <= cut {
            out.push(ParticleInit {
                position,
                radius: f64::from(r),
                density: Some(ps.grains.density),
                kind: 1,
                velocity: [0.0; 3],
                omega: [0.0; 3],
            });
        }
    }
    let top = (0..world.len())
        .filter_map(|id| world.position(id))
        .map(|x| f64::from(x[2]))
        .fold(0.0, f64::max);
    if top < cut {
        return Err(SettleError::TooFewParticles {
            origin: scene.origin.clone(),
            top_m: top,
            height_m: ps.flow.height,
            fill: ps.grains.fill,
        });
    }
    Ok(Ok((out, mean_speed)))
}

/// Cells of the neighbour grid over the domain of `params` (cutoff 2·r_max + skin).
pub(crate) fn cell_count(params: &Params, r_max: f64) -> usize {
    let cutoff = 2.0 * r_max + f64::from(params.skin);
    let d = &params.domain;
    (0..3)
        .map(|a| (f64::from(d.hi[a] - d.lo[a]) / cutoff).floor() + 1.0)
        .product::<f64>()
        .min(1e9) as usize
}

/// A key of everything the settled packing depends on.
fn cache_key(ps: &PylonScene, params: &Params) -> u64 {
    let g = &ps.grains;
    let walls: heapless::Vec<_, { sionne_kernel::MAX_WALLS }> = params.walls.clone();
    let text = format!(
        "v2 {} {:?} {:?} {:?} {:?} {:?} {:?} {:?} {:?} {:?} {:?} {:?} {:?} {:?} {:?}",
        sionne_kernel::math::PRECISION,
        (
            g.seed,
            g.radius_mean,
            g.radius_std,
            g.radius_min,
            g.radius_max,
            g.density,
            g.fill
        ),
        geometry::tile(ps),
        ps.flow.height,
        (ps.flow.settle_time, ps.flow.settle_drag_time),
        "tile",
        params.dt,
        params.gravity,
        params.contact,
        params.domain,
        walls,
        params.skin,
        params.max_overlap_ratio,
        env!("CARGO_PKG_VERSION"),
        params.dt_safety,
    );
    let mut h = Fnv1a::new();
    h.write(text.as_bytes());
    h.finish()
}
