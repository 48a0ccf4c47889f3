//! Parsing a pylon scene: a scene file with a `[flow]` table (its `[flow]`, `[pylon]`,
//! `[sensors]`, `[particles]` and `[run]` keys are written once, in
//! `docs/scene-format.md`, the [`crate::scene`] module's documentation), and the checks
//! across its tables: walls the kernel can build, the walls mode's clearance, at most
//! [`MAX_CELLS`] cells, a measurement window that holds samples.

use super::{FlowSpec, GrainSpec, Mode, ProfileKind, PylonScene, PylonSpec, SensorSpec};
use crate::scene::{
    self, DomainSpec, GenerateSpec, ParticleSource, ParticleSpec, RunDefaults, RunSpec, Scene,
    SceneError, Section, Tiling,
};
use sionne_kernel::MAX_CELLS;
use std::path::Path;
use toml::Table;

/// Parse a pylon scene from its base-merged root table ([`scene::root_table`]): the
/// generic scene the kernel runs (the settling's domain and generator) and the pylon
/// scene's own tables.
///
/// # Errors
///
/// A one-line [`SceneError`] naming the scene, the table and the key.
pub fn parse(
    root: &Table,
    origin: &str,
    text: &str,
    base: &Path,
) -> Result<(Scene, PylonScene), SceneError> {
    let top = Section::new(
        origin,
        String::new(),
        root,
        &["flow", "pylon", "sensors", "particles", "contact", "run"],
    )?;
    let empty = Table::new();
    let sub = |name: &str, known: &[&str]| -> Result<Section, SceneError> {
        let t = top.table_opt(name)?.unwrap_or(&empty);
        Section::new(origin, format!("[{name}]"), t, known)
    };
    let flow_s = sub(
        "flow",
        &[
            "mode",
            "profile",
            "velocity",
            "height",
            "length",
            "width",
            "segment_height",
            "forcing_length",
            "forcing_time",
            "settle_time",
            "settle_drag_time",
            "ramp_time",
            "wall_clearance",
        ],
    )?;
    let flow = parse_flow(&flow_s)?;
    let pylon_s = sub("pylon", &["x", "width", "length", "wedge_half_angle"])?;
    let pylon = parse_pylon(&pylon_s, &flow)?;
    let sensors_s = sub(
        "sensors",
        &[
            "lowest",
            "spacing",
            "count",
            "cell_area",
            "cell_offset",
            "rate",
            "start",
            "probe_length",
            "probe_width",
            "probe_height",
            "probe_gap",
            "diagnostics_rate",
        ],
    )?;
    let sensors = parse_sensors(&sensors_s, &flow, &pylon)?;
    let particles_s = sub(
        "particles",
        &[
            "seed",
            "radius_mean",
            "radius_std",
            "radius_min",
            "radius_max",
            "density",
            "cache",
            "fill",
        ],
    )?;
    let grains = parse_grains(&particles_s, base)?;
    let contact_keys: Vec<&str> = scene::CONTACT_KEYS
        .iter()
        .chain(scene::BOND_KEYS)
        .copied()
        .collect();
    let contact_section = Section::new(
        origin,
        "[contact]".to_owned(),
        top.table_req("contact")?,
        &contact_keys,
    )?;
    let contact = scene::parse_contact(&contact_section)?;
    let bond = scene::parse_bond(&contact_section)?;
    let sigma_coh = contact_section.f64_opt("sigma_coh")?.unwrap_or(0.0);
    let run_s = sub("run", &[scene::RUN_KEYS, &["dt_ratio"]].concat())?;
    let (run, dt_ratio) = parse_run(&run_s)?;

    let pylon_scene = PylonScene {
        flow,
        pylon,
        sensors,
        grains,
        dt_ratio,
        sigma_coh,
        gravity_down_mps2: -run.gravity[2],
    };
    check_scene(&pylon_scene, &run, &flow_s, &pylon_s, &sensors_s)?;
    let fill = super::geometry::fill_region(&pylon_scene);
    let domain = super::geometry::settle_domain(&pylon_scene, &fill);
    let g = &pylon_scene.grains;
    let particles = ParticleSpec {
        source: ParticleSource::Generate(GenerateSpec {
            seed: g.seed,
            lo: fill.lo,
            hi: fill.hi,
            radius_mean: g.radius_mean,
            radius_std: g.radius_std,
            radius_min: g.radius_min,
            radius_max: g.radius_max,
            count: Some(fill.count),
        }),
        density: g.density,
        fixed_types: Vec::new(),
    };
    let tile = super::geometry::tile(&pylon_scene);
    let scene = Scene {
        origin: origin.to_owned(),
        domain: DomainSpec {
            lo: domain.lo,
            hi: domain.hi,
            periodic: domain.periodic,
            floor: true,
        },
        particles,
        contact,
        run,
        walls: Vec::new(),
        bond,
        source_text: text.to_owned(),
        tiling: Some(Tiling {
            copies: tile.n[0].saturating_mul(tile.n[1]),
        }),
    };
    Ok((scene, pylon_scene))
}

/// The preset `name` parsed as a pylon scene (for the pylon's unit tests).
#[cfg(test)]
pub(crate) fn preset(name: &str) -> (Scene, PylonScene) {
    let (_, _, text) = scene::PRESETS
        .iter()
        .find(|p| p.0 == name)
        .expect("a preset");
    let origin = format!("preset:{name}");
    let root = scene::root_table(text, &origin, Path::new(".")).expect("parses");
    parse(&root, &origin, text, Path::new(".")).expect("a pylon preset")
}

/// The checks that need more than one table: the end walls and the pylon as the kernel
/// will build them, the walls mode's clearance, and a measurement window that holds
/// samples (when the scene gives its length and time step; the run checks it again with
/// the time step it derives, see [`super::limits::check_window`]).
fn check_scene(
    ps: &PylonScene,
    run: &RunSpec,
    flow_s: &Section,
    pylon_s: &Section,
    sensors_s: &Section,
) -> Result<(), SceneError> {
    if let Err(e) = super::geometry::walls(ps, true) {
        return Err(match e {
            super::geometry::WallsError::Segments { .. } => flow_s.err("segment_height", e),
            super::geometry::WallsError::Prism(_) => {
                pylon_s.err("width, length, wedge_half_angle", e)
            }
        });
    }
    if ps.flow.mode == Mode::Walls && ps.pylon.x <= ps.flow.wall_clearance {
        return Err(flow_s.err(
            "wall_clearance",
            format!(
                "the upstream wall starts at x = 0, already within {} m of the pylon at x = {} m \
                 ([pylon] x): lower wall_clearance below {} or move the pylon downstream",
                ps.flow.wall_clearance, ps.pylon.x, ps.pylon.x
            ),
        ));
    }
    let fits = super::geometry::cells_below_surface(ps);
    match ps.sensors.count {
        Some(n) if n > MAX_CELLS => {
            return Err(sensors_s.err(
                "count",
                format!(
                    "at most {MAX_CELLS}, found {n}: the recording and the live stream carry \
                     {MAX_CELLS} cells (the kernel's MAX_CELLS)"
                ),
            ))
        }
        None if fits > MAX_CELLS => {
            return Err(sensors_s.err(
                "spacing",
                format!(
                    "{} m from lowest = {} m gives {fits} cells below the flow height, more than \
                     the {MAX_CELLS} the recording and the live stream carry: set [sensors] \
                     count (at most {MAX_CELLS}) or a larger spacing",
                    ps.sensors.spacing, ps.sensors.lowest
                ),
            ))
        }
        _ => {}
    }
    let duration = match (run.duration, run.steps) {
        (Some(d), _) => Some(d),
        (None, Some(n)) if ps.dt_ratio.is_none() => Some(n as f64 * run.dt),
        _ => None,
    };
    if let Some(duration) = duration {
        let dt = ps.dt_ratio.is_none().then_some(run.dt);
        super::limits::window_samples(ps, duration, dt)
            .map_err(|m| SceneError(format!("{}: {m}", sensors_s.origin)))?;
    }
    Ok(())
}

fn parse_flow(s: &Section) -> Result<FlowSpec, SceneError> {
    let mode = match s.str_opt("mode")?.unwrap_or("walls") {
        "walls" => Mode::Walls,
        "recirculating" => Mode::Recirculating,
        other => {
            return Err(s.err(
                "mode",
                format!("unknown mode \"{other}\" (expected \"walls\" or \"recirculating\")"),
            ))
        }
    };
    let profile = match s.str_opt("profile")?.unwrap_or("plug") {
        "plug" => ProfileKind::Plug,
        "shear" => ProfileKind::Shear,
        other => {
            return Err(s.err(
                "profile",
                format!("unknown profile \"{other}\" (expected \"plug\" or \"shear\")"),
            ))
        }
    };
    let positive = |key: &str, default: f64| -> Result<f64, SceneError> {
        s.positive(key, s.f64_opt(key)?.unwrap_or(default))
    };
    let velocity = s.non_negative("velocity", s.f64_req("velocity")?)?;
    let height = positive("height", 4.0)?;
    let length = positive("length", 10.0)?;
    let width = positive("width", 7.0)?;
    Ok(FlowSpec {
        mode,
        profile,
        velocity,
        height,
        length,
        width,
        segment_height: positive("segment_height", 0.1)?,
        forcing_length: positive("forcing_length", 0.2 * length)?,
        forcing_time: positive("forcing_time", 0.02)?,
        settle_time: positive("settle_time", 1.0)?,
        settle_drag_time: positive("settle_drag_time", 0.3)?,
        ramp_time: s.non_negative("ramp_time", s.f64_opt("ramp_time")?.unwrap_or(0.0))?,
        wall_clearance: positive("wall_clearance", 1.0)?,
    })
}

fn parse_pylon(s: &Section, flow: &FlowSpec) -> Result<PylonSpec, SceneError> {
    let x = s.f64_opt("x")?.unwrap_or(0.6 * flow.length);
    if !(x > 0.0 && x < flow.length) {
        return Err(s.err(
            "x",
            format!(
                "the leading edge must lie inside the flow length (0, {}) m, found {x}",
                flow.length
            ),
        ));
    }
    let width = s.positive("width", s.f64_opt("width")?.unwrap_or(0.60))?;
    if width >= flow.width {
        return Err(s.err(
            "width",
            format!(
                "the pylon ({width} m) must be narrower than the flow ([flow] width = {} m)",
                flow.width
            ),
        ));
    }
    let length = s.positive("length", s.f64_opt("length")?.unwrap_or(0.6))?;
    let angle = s.f64_opt("wedge_half_angle")?.unwrap_or(45.0);
    if !(angle > 5.0 && angle <= 90.0) {
        return Err(s.err(
            "wedge_half_angle",
            format!("must be in (5, 90] degrees, found {angle}"),
        ));
    }
    Ok(PylonSpec {
        x,
        width,
        length,
        wedge_half_angle_deg: angle,
    })
}

fn parse_sensors(
    s: &Section,
    flow: &FlowSpec,
    pylon: &PylonSpec,
) -> Result<SensorSpec, SceneError> {
    let positive = |key: &str, default: f64| -> Result<f64, SceneError> {
        s.positive(key, s.f64_opt(key)?.unwrap_or(default))
    };
    let lowest = positive("lowest", 0.5)?;
    if lowest >= flow.height {
        return Err(s.err(
            "lowest",
            format!(
                "the lowest cell ({lowest} m) must lie below the flow height ({} m)",
                flow.height
            ),
        ));
    }
    let spacing = positive("spacing", 1.0)?;
    let count = s
        .int_opt("count", 1, u64::MAX)?
        .map(|c| usize::try_from(c).unwrap_or(usize::MAX));
    let cell_offset = s.f64_opt("cell_offset")?.unwrap_or(0.0);
    if cell_offset.abs() >= 0.5 * pylon.width {
        return Err(s.err(
            "cell_offset",
            format!(
                "must lie on the wedge, |offset| < half the pylon width ({} m), found {cell_offset}",
                0.5 * pylon.width
            ),
        ));
    }
    let rate = positive("rate", 1000.0)?;
    Ok(SensorSpec {
        lowest,
        spacing,
        count,
        cell_area: positive("cell_area", 0.008)?,
        cell_offset,
        rate,
        start: s.non_negative("start", s.f64_opt("start")?.unwrap_or(0.2))?,
        probe_length: positive("probe_length", 0.2)?,
        probe_width: positive("probe_width", 0.2)?,
        probe_height: positive("probe_height", 0.2)?,
        probe_gap: s.non_negative("probe_gap", s.f64_opt("probe_gap")?.unwrap_or(0.0))?,
        diagnostics_rate: positive("diagnostics_rate", 50.0)?,
    })
}

/// The default `[particles] fill`: 15 % more particles than fill the flow height at the
/// assumed packing fraction, so that the cut surface lies inside the settled packing.
const DEFAULT_FILL: f64 = 1.15;
/// The largest `[particles] fill` (twice the particles: the settling costs twice as much).
const MAX_FILL: f64 = 2.0;

fn parse_grains(s: &Section, base: &Path) -> Result<GrainSpec, SceneError> {
    let positive = |key: &str, default: f64| -> Result<f64, SceneError> {
        s.positive(key, s.f64_opt(key)?.unwrap_or(default))
    };
    let radius_mean = positive("radius_mean", 0.040)?;
    let radius_std = s.non_negative("radius_std", s.f64_opt("radius_std")?.unwrap_or(0.004))?;
    let radius_min = positive("radius_min", 0.032)?;
    let radius_max = positive("radius_max", 0.048)?;
    if !(radius_min <= radius_mean && radius_mean <= radius_max) {
        return Err(s.err(
            "radius_mean",
            format!(
                "need radius_min <= radius_mean <= radius_max, found {radius_min}, {radius_mean}, {radius_max}"
            ),
        ));
    }
    let cache = match s.str_opt("cache")? {
        None => None,
        Some(c) if c.trim().is_empty() => {
            return Err(s.err("cache", "must name a folder, found an empty string"))
        }
        Some(c) => {
            let dir = std::path::absolute(base.join(c))
                .map_err(|e| s.err("cache", format!("cannot resolve {c}: {e}")))?;
            // Refused now rather than after the settling, which it would outlive by minutes.
            if dir.exists() && !dir.is_dir() {
                return Err(s.err(
                    "cache",
                    format!(
                        "{} is not a folder: name a folder for the settled packings",
                        dir.display()
                    ),
                ));
            }
            Some(dir)
        }
    };
    let fill = s.f64_opt("fill")?.unwrap_or(DEFAULT_FILL);
    if !(fill.is_finite() && (1.0..=MAX_FILL).contains(&fill)) {
        return Err(s.err(
            "fill",
            format!("must lie in [1, {MAX_FILL}] (the packing generated over the settled one), found {fill}"),
        ));
    }
    Ok(GrainSpec {
        seed: s.int_opt("seed", 0, u64::MAX)?.unwrap_or(1),
        radius_mean,
        radius_std,
        radius_min,
        radius_max,
        density: positive("density", 500.0)?,
        cache,
        fill,
    })
}

fn parse_run(s: &Section) -> Result<(RunSpec, Option<f64>), SceneError> {
    let dt = s.f64_opt("dt")?.map(|d| s.positive("dt", d)).transpose()?;
    let ratio = s
        .f64_opt("dt_ratio")?
        .map(|r| s.positive("dt_ratio", r))
        .transpose()?;
    if dt.is_some() && ratio.is_some() {
        return Err(s.err("dt_ratio", "give either dt or dt_ratio, not both"));
    }
    // A dt_ratio is resolved from the critical step once the particles exist (`flow`).
    let run = scene::run_spec(
        s,
        dt.unwrap_or(0.0),
        RunDefaults {
            skin_ratio: 1.0,
            max_overlap_ratio: 1.0,
            overlap: scene::OverlapSpec::Measure,
        },
    )?;
    if run.gravity[2] >= 0.0 {
        return Err(s.err(
            "gravity",
            "the snow settles and flows on the floor z = 0: gravity must point down (a negative z \
             component)",
        ));
    }
    let ratio = if dt.is_none() {
        Some(ratio.unwrap_or(0.1))
    } else {
        None
    };
    Ok((run, ratio))
}
