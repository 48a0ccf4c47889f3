//! The flow phase of a pylon scene, and its report.
//!
//! 1. the time step: `run.dt`, or `run.dt_ratio` × the critical step (of the settling
//!    parameters for the settling, of the flow parameters — bond included — for the flow);
//! 2. the settled packing ([`super::settle`]);
//! 3. every particle starts with u(z) and the drive — the end walls moving with the
//!    profile (walls mode) or the forcing band (recirculating) — is on from the start, so
//!    the packing moves as a whole and only the pylon meets the flow, as a front would;
//!    with `flow.ramp_time` > 0 the packing starts at rest instead and the drive rises
//!    linearly to full over that time (a piston accelerating the snow);
//! 4. the instruments are read at the sampling rate; the statistics start at
//!    `sensors.start`;
//! 5. a kernel stop is explained by [`super::limits`].

use super::error::FlowError;
use super::force_field::{ForceChains, ForceField};
use super::instruments::{Instruments, Reading, Stats, FACE_BAND_M};
use super::limits;
use super::overlap::{self, OverlapMeter};
use super::plan_view::PlanView;
use super::{geometry, settle, Mode, ProfileKind, PylonScene};
use crate::arena::{Arena, Room, Stage};
use crate::build::{self, Built};
use crate::driver::{self, Length, Output, RunOptions, Samples, Scenario};
use crate::error::Error;
use crate::output::set::{Outputs, TelemetrySetup};
use crate::output::summary::{
    FaceBand, FaceLoad, HalfWindow, PylonReport, SensorReport, StudyReference, Summary,
};
use crate::probe::ProbeOptions;
use crate::scene::{ParticleInit, Scene};
use crate::telemetry::{CellGeometry, FaceLoadSample, PylonGeometry, RunInfo, MAX_FACE_BANDS};
use crate::threads::Threads;
use sionne_kernel::{
    Domain, Params, PressureSample, Real, Sphere, VelocitySample, World, MAX_CELLS,
};
use std::fmt::Write as _;

/// Time step of the settling over the critical step (just under the default bound 0.2).
const SETTLE_DT_RATIO: f64 = 0.19;

fn half_window(s: &Stats) -> HalfWindow {
    HalfWindow {
        pressure_mean_pa: s.mean(),
        pressure_std_pa: s.std(),
        samples: s.n,
    }
}

/// The flow as a scenario of the run loop: its instruments at their rate (and once at
/// step 0 for the recording, outside the statistics), and [`limits::explain`] for a stop.
struct Flow<'a> {
    scene: &'a Scene,
    ps: &'a PylonScene,
    instruments: Instruments,
    overlap: OverlapMeter,
    /// The run's threads (the overlap walk runs on them).
    threads: &'a Threads,
    dt: f64,
}

impl Scenario for Flow<'_> {
    fn observe(
        &mut self,
        world: &World<'_>,
        params: &Params,
        step: u64,
    ) -> Result<Option<Samples>, Error> {
        let time = step as f64 * self.dt;
        self.overlap
            .after_step(world, params, self.threads, step, time);
        let reading = if step == 0 {
            Some(self.instruments.read(world, params, step, time)?)
        } else {
            self.instruments
                .after_step(world, params, self.ps, step, time)?
        };
        Ok(reading.map(|r| samples(&r, &self.instruments.heights)))
    }

    fn explain(
        &self,
        err: &sionne_kernel::Error,
        world: &World<'_>,
        params: &Params,
        time_s: f64,
    ) -> String {
        limits::explain(err, world, self.scene, self.ps, params, time_s)
    }

    fn phase(&self) -> &'static str {
        "flow"
    }
}

/// Run a pylon scene, with telemetry when asked (the instruments' readings at their rate,
/// the run status, particle frames, bond events; Ctrl-C then stops the run cleanly).
///
/// # Errors
///
/// A one-line message for a configuration that cannot run (before any step), or a
/// telemetry failure. A kernel stop during the flow returns `Ok` with the summary's
/// `error` set.
#[allow(clippy::too_many_lines)]
pub fn run(
    scene: &Scene,
    ps: &PylonScene,
    opts: &RunOptions,
    telemetry: Option<&ProbeOptions>,
) -> Result<Summary, Error> {
    let o = &scene.origin;
    let threads = Threads::new(opts.threads)?;
    let length = opts
        .length
        .or(scene.run.steps.map(Length::Steps))
        .or(scene.run.duration.map(Length::Duration))
        .ok_or_else(|| {
            format!("{o}: no run length: give --steps or --duration, or set run.duration")
        })?;

    if let Length::Duration(t) = length {
        check_wall_travel(scene, ps, t)?;
        limits::check_window(scene, ps, t, None)?;
    }
    // Settling: cohesionless, walls at rest.
    let generated = crate::packing::load_particles(scene)?;
    let mut settle_params = flow_params(scene, ps, &generated, false)?;
    settle_params.walls.clear();
    settle_params
        .walls
        .push(sionne_kernel::Wall::floor(0.0))
        .map_err(|_| FlowError::WallTable)?;
    settle_params.bond = None;
    settle_params.forcing = Some(geometry::settle_drag(ps));
    let settle_box = geometry::settle_domain(ps, &geometry::fill_region(ps));
    settle_params.domain = domain(&settle_box);
    // The settling only needs to end at rest: it steps at close to the stability bound.
    let settle_dt = SETTLE_DT_RATIO * critical_step(&settle_params, &generated, ps.grains.density)?;
    settle_params.dt = settle_dt as Real;
    let settled = match settle::settled_packing(scene, ps, &settle_params, &threads, opts.progress)?
    {
        settle::Settling::Done(s) => s,
        settle::Settling::Interrupted(summary) => return Ok(*summary),
    };

    // The flow.
    let mut params = flow_params(scene, ps, &settled.particles, true)?;
    let (dt, ratio) = time_step(scene, ps, &params, &settled.particles)?;
    params.dt = dt as Real;
    let steps = match length {
        Length::Steps(n) => n,
        Length::Duration(t) => (t / dt).round() as u64,
    };
    let duration = steps as f64 * dt;
    // A requested duration was checked above (whole steps end within half a step of it,
    // and that extra travel is not what the clearance guards against); a step count only
    // has a duration now.
    if let Length::Steps(_) = length {
        check_wall_travel(scene, ps, duration)?;
    }
    limits::check_window(scene, ps, duration, Some(dt))?;
    let flow_box = geometry::flow_domain(ps, duration);
    params.domain = domain(&flow_box);
    let Built { mut capacity, .. } = build::build(scene, &settled.particles)?;
    capacity.cells = capacity
        .cells
        .max(settle::cell_count(&params, ps.grains.radius_max));
    let room = Room::new(scene, settled.particles.len());
    let mut stage = Stage::new(capacity, room).map_err(FlowError::Kernel)?;
    let mut world = stage.world().map_err(FlowError::Kernel)?;
    params.ramp_time = ps.flow.ramp_time as Real;
    let start_fraction = if ps.flow.ramp_time > 0.0 { 0.0 } else { 1.0 };
    for p in &settled.particles {
        let u = start_fraction * geometry::velocity_at(ps, p.position[2]);
        world
            .spawn(Sphere {
                position: p.position.map(|c| c as Real),
                velocity: [u as Real, 0.0, 0.0],
                omega: [0.0; 3],
                radius: p.radius as Real,
                density: p.density.unwrap_or(ps.grains.density) as Real,
                fixed: false,
            })
            .map_err(|e| format!("{o}: {e}"))?;
    }
    let parked = world.park();
    stage.park(parked);
    let pylon_wall = params.walls.len() - 1;
    let instruments = Instruments::new(ps, pylon_wall, dt, duration);
    let overlap = OverlapMeter::new(ps, scene.run.overlap, pylon_wall, instruments.sample_every);
    let mut flow = Flow {
        scene,
        ps,
        instruments,
        overlap,
        threads: &threads,
        dt,
    };
    let setup = telemetry.map(|options| TelemetrySetup {
        options,
        info: run_info(scene, ps, &params, &flow.instruments),
        domain: params.domain,
        instruments: true,
    });
    let mut outputs = Outputs::open(opts, steps, dt, setup);
    let mut chains = match &opts.force_chains {
        Some(p) => Some(ForceChains::new(
            crate::output::check_one("--force-chains", p)?,
            ps.clone(),
        )),
        None => None,
    };
    let mut plan = match (&opts.plan_view, &opts.plan_chains) {
        (None, None) => None,
        (velocity, chains) => {
            let check = |option, p: &Option<std::path::PathBuf>| {
                p.as_ref()
                    .map(|p| crate::output::check_one(option, p))
                    .transpose()
            };
            Some(PlanView::new(
                ps,
                (flow_box.lo[0], flow_box.hi[0]),
                check("--plan-view", velocity)?,
                check("--plan-chains", chains)?,
            ))
        }
    };
    let extra = [
        chains.as_mut().map(|c| c as &mut dyn Output),
        plan.as_mut().map(|p| p as &mut dyn Output),
    ];
    let outcome = driver::drive(
        &mut stage,
        &params,
        dt,
        &threads,
        steps,
        &mut flow,
        &mut outputs.list(extra.into_iter().flatten()),
        o,
    );
    let world = stage.world().map_err(FlowError::Kernel)?;
    let done = world.step_count();
    let flow_time = done as f64 * dt;
    let report = report(
        scene,
        ps,
        &flow.instruments,
        &settled,
        flow_time,
        ratio,
        outcome.max_overlap,
        outcome.wall_s,
    );
    let report = PylonReport {
        overlap: Some(flow.overlap.report()),
        ..report
    };
    Ok(Summary {
        pylon: Some(report),
        ..Summary::of(o, &world, &params, dt, &threads, &outcome)
    })
}

/// The telemetry's sample types for one instrument reading (at most [`MAX_CELLS`] heights
/// and [`MAX_FACE_BANDS`] face bands).
fn samples(r: &Reading, heights: &[f64]) -> Samples {
    let n = heights.len().min(MAX_CELLS);
    let mut p = PressureSample {
        time_s: r.time_s,
        step: r.step,
        count: n as u32,
        pad: 0,
        pressure_pa: [0.0; MAX_CELLS],
        height_m: [0.0; MAX_CELLS],
    };
    let mut u = VelocitySample {
        time_s: r.time_s,
        step: r.step,
        count: n as u32,
        pad: 0,
        velocity_mps: [0.0; MAX_CELLS],
        height_m: [0.0; MAX_CELLS],
    };
    for k in 0..n {
        p.pressure_pa[k] = r.pressure_pa[k];
        p.height_m[k] = heights[k];
        // An empty probe reads NaN (no particle to measure), not 0 m/s.
        u.velocity_mps[k] = if r.velocity[k].count > 0 {
            r.velocity[k].velocity
        } else {
            f64::NAN
        };
        u.height_m[k] = heights[k];
    }
    let mut face_load = FaceLoadSample {
        time_s: r.time_s,
        step: r.step,
        pressure_pa: r.face_pa,
        ..FaceLoadSample::ZERO
    };
    let bands = r.face_bands_pa.len().min(MAX_FACE_BANDS);
    face_load.count = bands as u32;
    for (k, &band_pa) in r.face_bands_pa[..bands].iter().enumerate() {
        [face_load.z_lo_m[k], face_load.z_hi_m[k]] = band_z(k);
        face_load.band_pa[k] = band_pa;
    }
    Samples {
        pressure: p,
        velocity: u,
        face_load,
    }
}

/// The recording's description of the run: the scene's and the pylon's settings, and
/// the pylon and its cells for the 3D view.
fn run_info(scene: &Scene, ps: &PylonScene, params: &Params, inst: &Instruments) -> RunInfo {
    let mut info = crate::probe::run_info(scene);
    info.metadata
        .push(("pylon_scene".into(), format!("{ps:?}")));
    info.metadata
        .push(("dt_s".into(), format!("{:?}", params.dt)));
    let radius = (ps.sensors.cell_area / std::f64::consts::PI).sqrt();
    info.geometry = Some(PylonGeometry {
        footprint_xy: geometry::pylon_corners(ps),
        z_range: [0.0, f64::from(params.domain.hi[2])],
        cells: inst
            .heights
            .iter()
            .map(|&z| CellGeometry {
                center: geometry::cell_center(ps, z),
                normal: geometry::cell_normal(ps),
                radius,
            })
            .collect(),
    });
    info
}

/// The flow's step parameters: the scene's contact, bond and run settings with the
/// scene's walls (moving when `moving`), forcing band and flow domain for `particles`.
fn flow_params(
    scene: &Scene,
    ps: &PylonScene,
    particles: &[ParticleInit],
    moving: bool,
) -> Result<Params, FlowError> {
    let Built { mut params, .. } = build::build(scene, particles)?;
    let (walls, _) = geometry::walls(ps, moving)?;
    params.walls.clear();
    for w in walls {
        params.walls.push(w).map_err(|_| FlowError::TooManyWalls {
            origin: scene.origin.clone(),
        })?;
    }
    params.forcing = geometry::forcing(ps);
    params.domain = domain(&geometry::flow_domain(ps, 0.0));
    Ok(params)
}

fn domain(b: &geometry::Box3) -> Domain {
    Domain {
        lo: b.lo.map(|c| c as Real),
        hi: b.hi.map(|c| c as Real),
        periodic: b.periodic,
    }
}

/// The time step (s) and its ratio to the critical step of `params` for `particles`:
/// `run.dt` when the scene gives it, else `run.dt_ratio` × the critical step.
fn time_step(
    scene: &Scene,
    ps: &PylonScene,
    params: &Params,
    particles: &[ParticleInit],
) -> Result<(f64, f64), FlowError> {
    let dt_crit = critical_step(params, particles, ps.grains.density)?;
    match ps.dt_ratio {
        Some(r) => Ok((r * dt_crit, r)),
        None => Ok((scene.run.dt, scene.run.dt / dt_crit)),
    }
}

/// The critical step of `params` for `particles` (it depends only on the lightest and
/// the heaviest particle, so a world of those two is enough).
fn critical_step(
    params: &Params,
    particles: &[ParticleInit],
    density: f64,
) -> Result<f64, FlowError> {
    let by_radius = |a: &&ParticleInit, b: &&ParticleInit| a.radius.total_cmp(&b.radius);
    let (Some(small), Some(large)) = (
        particles.iter().min_by(by_radius),
        particles.iter().max_by(by_radius),
    ) else {
        return Err(FlowError::NoParticles);
    };
    let mut arena = Arena::new(sionne_kernel::Capacity::for_particles(2, 1));
    let mut world = arena.world()?;
    for (k, p) in [small, large].iter().enumerate() {
        world.spawn(Sphere {
            position: [k as Real, 0.0, 0.0],
            velocity: [0.0; 3],
            omega: [0.0; 3],
            radius: p.radius as Real,
            density: p.density.unwrap_or(density) as Real,
            fixed: false,
        })?;
    }
    Ok(world.critical_step(params))
}

/// Walls mode: the upstream wall (its fastest segment) must stay `wall_clearance` away
/// from the pylon's leading edge for the whole run.
fn check_wall_travel(scene: &Scene, ps: &PylonScene, duration: f64) -> Result<(), FlowError> {
    if ps.flow.mode != Mode::Walls || ps.flow.velocity <= 0.0 {
        return Ok(());
    }
    let room = ps.pylon.x - ps.flow.wall_clearance;
    // The fastest segment: the surface's.
    let u = geometry::surface_velocity(ps);
    let travel = u * geometry::drive_travel(ps, duration);
    if travel > room * (1.0 + 1e-9) {
        return Err(FlowError::WallTravel {
            origin: scene.origin.clone(),
            duration,
            travel,
            speed: u,
            clearance: ps.flow.wall_clearance,
            pylon_x: ps.pylon.x,
        });
    }
    Ok(())
}

/// Bottom and top of the face's band `k` (from the floor up), m.
fn band_z(k: usize) -> [f64; 2] {
    [k as f64 * FACE_BAND_M, (k + 1) as f64 * FACE_BAND_M]
}

/// The upstream face's load over the window, whole and in bands.
fn face_load(inst: &Instruments) -> FaceLoad {
    let f = &inst.face;
    FaceLoad {
        projected_area_m2: inst.face_area_m2,
        pressure_mean_pa: f.all.mean(),
        pressure_std_pa: f.all.std(),
        pressure_se_pa: f.se(),
        samples: f.all.n,
        first_half: half_window(&f.halves[0]),
        second_half: half_window(&f.halves[1]),
        bands: inst
            .face_bands
            .iter()
            .enumerate()
            .map(|(k, b)| FaceBand {
                z_lo_m: band_z(k)[0],
                z_hi_m: band_z(k)[1],
                pressure_mean_pa: b.all.mean(),
                pressure_se_pa: b.se(),
                samples: b.all.n,
            })
            .collect(),
    }
}

#[allow(clippy::too_many_arguments)]
fn report(
    scene: &Scene,
    ps: &PylonScene,
    inst: &Instruments,
    settled: &settle::Settled,
    flow_time: f64,
    ratio: f64,
    max_overlap: f64,
    wall_s: f64,
) -> PylonReport {
    let g = {
        let g = scene.run.gravity;
        (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt()
    };
    let sigma_zz = inst.sigma_zz.mean();
    let sensors = inst
        .heights
        .iter()
        .enumerate()
        .map(|(k, &z)| SensorReport {
            height_m: z,
            pressure_mean_pa: inst.pressure[k].all.mean(),
            pressure_std_pa: inst.pressure[k].all.std(),
            pressure_se_pa: inst.pressure[k].se(),
            velocity_mean_mps: inst.velocity[k].mean(),
            velocity_std_mps: inst.velocity[k].std(),
            samples: inst.pressure[k].all.n,
            empty_probe_samples: inst.empty_probe[k],
            approach_velocity_mps: inst.approach_velocity[k].mean(),
            first_half: Some(half_window(&inst.pressure[k].halves[0])),
            second_half: Some(half_window(&inst.pressure[k].halves[1])),
        })
        .collect();
    let mut report = PylonReport {
        mode: ps.flow.mode.name().to_owned(),
        profile: match ps.flow.profile {
            ProfileKind::Plug => "plug",
            ProfileKind::Shear => "shear",
        }
        .to_owned(),
        imposed_velocity_mps: ps.flow.velocity,
        velocity_mean_mps: ps.flow.velocity,
        velocity_surface_mps: geometry::surface_velocity(ps),
        seed: Some(ps.grains.seed),
        flow_height_m: ps.flow.height,
        sigma_coh_pa: ps.sigma_coh,
        froude: ps.flow.velocity / (g * ps.flow.height).sqrt(),
        bond_number: sigma_zz.filter(|s| *s > 0.0).map(|s| ps.sigma_coh / s),
        bulk_density_kg_m3: inst.bulk_density.mean(),
        sigma_zz_pa: sigma_zz,
        sensors,
        flow_time_s: flow_time,
        dt_ratio: ratio,
        sample_every_steps: inst.sample_every,
        impact_overlap_ratio: limits::impact_overlap_ratio(scene, ps),
        max_overlap_ratio_seen: max_overlap,
        particles_generated: settled.generated,
        packing_from_cache: settled.from_cache,
        settle_wall_s: settled.wall_s,
        settle_mean_speed_mps: settled.mean_speed,
        wall_s_per_simulated_s: (flow_time > 0.0).then(|| wall_s / flow_time),
        contact_force_median_n: inst.force_field.as_ref().and_then(ForceField::median),
        contact_force_peak_n: inst.force_field.as_ref().and_then(ForceField::peak),
        force_profile: inst
            .force_field
            .as_ref()
            .map(ForceField::profile)
            .unwrap_or_default(),
        overlap: None,
        reference: None,
        face_load: Some(face_load(inst)),
        se_rule: Some(crate::output::summary::SE_RULE.to_owned()),
        pressure_depth_average_se_pa: inst.depth_average.se(),
    };
    report.reference = Some(StudyReference::of(&report, g));
    report
}

/// The end-of-run table: per sensor height, pressure mean and std (kPa) and velocity
/// mean (m/s); then Fr, bulk density, σzz at mid-depth and Bo.
#[must_use]
pub fn format_report(r: &PylonReport) -> String {
    let mut s = format!(
        "{} {} flow, v = {} m/s depth-averaged ({} m/s at the surface), h = {} m, \
         sigma_coh = {} Pa, {:.3} s of flow\n",
        r.mode,
        r.profile,
        r.velocity_mean_mps,
        r.velocity_surface_mps,
        r.flow_height_m,
        r.sigma_coh_pa,
        r.flow_time_s
    );
    // A value that was not measured (no samples) reads "n/a", never 0.
    let opt = |x: Option<f64>, scale: f64, digits: usize| {
        x.map_or_else(|| "n/a".to_owned(), |v| format!("{:.*}", digits, v * scale))
    };
    s.push_str(
        "  height_m  p_mean_kPa  p_std_kPa  p_se_kPa  u_mean_m/s  u_approach_m/s  samples\n",
    );
    for c in r.sensors.iter().rev() {
        let _ = writeln!(
            s,
            "  {:>8.2}  {:>10}  {:>9}  {:>8}  {:>10}  {:>14}  {:>7}",
            c.height_m,
            opt(c.pressure_mean_pa, 1e-3, 3),
            opt(c.pressure_std_pa, 1e-3, 3),
            opt(c.pressure_se_pa, 1e-3, 3),
            opt(c.velocity_mean_mps, 1.0, 3),
            opt(c.approach_velocity_mps, 1.0, 3),
            c.samples
        );
    }
    let _ = writeln!(
        s,
        "  Fr = v/sqrt(g h) = {:.3}, bulk density = {} kg/m3, sigma_zz(h/2) = {} kPa, Bo = {}",
        r.froude,
        opt(r.bulk_density_kg_m3, 1.0, 1),
        opt(r.sigma_zz_pa, 1e-3, 3),
        opt(r.bond_number, 1.0, 3)
    );
    let _ = writeln!(
        s,
        "  contact force in front of the pylon: median {} N, peak {} N",
        opt(r.contact_force_median_n, 1.0, 2),
        opt(r.contact_force_peak_n, 1.0, 1)
    );
    if let Some(f) = &r.face_load {
        let _ = writeln!(
            s,
            "  upstream face ({:.3} m2 projected): p = {} +- {} kPa (SE), halves {} / {} kPa, \
             {} samples",
            f.projected_area_m2,
            opt(f.pressure_mean_pa, 1e-3, 3),
            opt(f.pressure_se_pa, 1e-3, 3),
            opt(f.first_half.pressure_mean_pa, 1e-3, 3),
            opt(f.second_half.pressure_mean_pa, 1e-3, 3),
            f.samples
        );
        for b in f.bands.iter().rev() {
            let _ = writeln!(
                s,
                "    band {:.0}-{:.0} m: p = {} +- {} kPa",
                b.z_lo_m,
                b.z_hi_m,
                opt(b.pressure_mean_pa, 1e-3, 3),
                opt(b.pressure_se_pa, 1e-3, 3)
            );
        }
    }
    if let Some(q) = &r.reference {
        let _ = writeln!(
            s,
            "  the study's definitions (at h/2): Fr = v/sqrt(g h/2) = {:.3}, p = {} kPa, \
             u_probe = {} m/s, u_imposed = {:.3} m/s, sigma_zz = {} kPa, Bo = {}, \
             peak/median force = {}",
            q.froude,
            opt(q.pressure_mid_pa, 1e-3, 3),
            opt(q.velocity_mid_mps, 1.0, 3),
            q.imposed_velocity_mid_mps,
            opt(q.sigma_zz_mid_pa, 1e-3, 3),
            opt(q.bond_number, 1.0, 3),
            opt(q.contact_force_peak_to_median, 1.0, 2)
        );
    }
    if let Some(o) = &r.overlap {
        s.push_str(&overlap::format(o));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_window_without_samples_reports_n_a_and_null_never_zero() {
        let empty = Stats::default();
        let sensor = SensorReport {
            height_m: 0.5,
            pressure_mean_pa: empty.mean(),
            pressure_std_pa: empty.std(),
            pressure_se_pa: None,
            velocity_mean_mps: empty.mean(),
            velocity_std_mps: empty.std(),
            samples: 0,
            empty_probe_samples: 0,
            approach_velocity_mps: None,
            first_half: Some(half_window(&empty)),
            second_half: Some(half_window(&empty)),
        };
        let report = PylonReport {
            mode: "walls".into(),
            profile: "plug".into(),
            imposed_velocity_mps: 4.0,
            velocity_mean_mps: 4.0,
            velocity_surface_mps: 4.0,
            seed: Some(1),
            flow_height_m: 1.5,
            sigma_coh_pa: 0.0,
            froude: 1.0,
            bond_number: None,
            bulk_density_kg_m3: None,
            sigma_zz_pa: None,
            sensors: vec![sensor],
            flow_time_s: 0.0,
            dt_ratio: 0.1,
            sample_every_steps: 10,
            impact_overlap_ratio: 0.01,
            max_overlap_ratio_seen: 0.0,
            particles_generated: 1,
            packing_from_cache: false,
            settle_wall_s: 0.0,
            settle_mean_speed_mps: 0.0,
            wall_s_per_simulated_s: None,
            contact_force_median_n: None,
            contact_force_peak_n: None,
            force_profile: Vec::new(),
            overlap: None,
            reference: None,
            face_load: None,
            se_rule: None,
            pressure_depth_average_se_pa: None,
        };
        let table = format_report(&report);
        let row = table.lines().nth(2).unwrap();
        assert_eq!(row.matches("n/a").count(), 5, "{row}");
        assert!(!row.contains("0.000"), "{row}");
        let json = serde_json::to_value(&report).unwrap();
        assert!(json["sensors"][0]["pressure_mean_pa"].is_null());
        assert!(json["sensors"][0]["first_half"]["pressure_std_pa"].is_null());
        assert!(json["wall_s_per_simulated_s"].is_null());
        // One sample is measured: its spread is 0.
        let mut one = Stats::default();
        one.add(3.0);
        assert_eq!((one.mean(), one.std()), (Some(3.0), Some(0.0)));
    }
}
