//! The tables of a plain scene: `[domain]`, `[particles]`, `[contact]`, `[run]`,
//! `[[wall]]`.

use super::{
    describe, BondReform, BondSpec, ContactSpec, DomainSpec, GenerateSpec, OverlapSpec,
    ParticleSource, ParticleSpec, RunSpec, SceneError, Section, WallSpec,
};
use std::path::{Path, PathBuf};
use toml::Value;

/// Largest neighbour skin a scene may ask for, in mean radii. The list is rebuilt when two
/// particles may have closed by the skin, so a particle travels half to all of it between
/// builds: a skin of 8 radii already lets it travel 4–8 radii — rebuilds are rare long
/// before that — while the pairs
/// listed grow with the cube of the reach 2 + skin: 320 a particle at 8, forty times the
/// default's 8. Beyond it the pair table only grows (at 1 000 the table of `bed-small`
/// alone would need terabytes).
pub const MAX_SKIN_RATIO: f64 = 8.0;

/// Largest `run.pairs_per_particle` a scene may ask for: the pairs in reach of a particle
/// at [`MAX_SKIN_RATIO`] are about 320, with bonds kept to their breaking stretch a few more.
pub const MAX_PAIRS_PER_PARTICLE: u64 = 1024;

/// Axis names for messages.
const AXES: [&str; 3] = ["x", "y", "z"];

pub(crate) fn parse_domain(s: &Section) -> Result<DomainSpec, SceneError> {
    let lo = s.vec3_req("lo")?;
    let hi = s.vec3_req("hi")?;
    for k in 0..3 {
        if lo[k] >= hi[k] {
            return Err(s.err(
                "hi",
                format!(
                    "must be greater than lo on every axis ({}: lo = {}, hi = {})",
                    AXES[k], lo[k], hi[k]
                ),
            ));
        }
    }
    let periodic = s.bool3_opt("periodic")?.unwrap_or([false; 3]);
    let floor = s.bool_opt("floor")?.unwrap_or(false);
    if floor && periodic[2] {
        return Err(s.err(
            "floor",
            "a floor needs a non-periodic z axis, but periodic[2] is true",
        ));
    }
    Ok(DomainSpec {
        lo,
        hi,
        periodic,
        floor,
    })
}

pub(crate) fn parse_particles(
    s: &Section,
    domain: &DomainSpec,
    base: &Path,
) -> Result<ParticleSpec, SceneError> {
    let density = s.positive("density", s.f64_opt("density")?.unwrap_or(500.0))?;
    let fixed_types = match s.table.get("fixed_types") {
        None => Vec::new(),
        Some(Value::Array(a)) => {
            let mut out = Vec::with_capacity(a.len());
            for (k, e) in a.iter().enumerate() {
                let t = match e {
                    Value::Integer(i) => u32::try_from(*i).ok().filter(|&t| t >= 1),
                    _ => None,
                };
                out.push(t.ok_or_else(|| {
                    s.err(
                        "fixed_types",
                        format!(
                            "expected an array of atom types (integers >= 1), element {} is {}",
                            k + 1,
                            describe(e)
                        ),
                    )
                })?);
            }
            out
        }
        Some(v) => {
            return Err(s.wrong_type("fixed_types", "an array of atom types (integers >= 1)", v))
        }
    };

    let packing = s.str_opt("packing")?;
    let generate = s.table_opt("generate")?;
    let source = match (packing, generate) {
        (Some(_), Some(_)) => {
            return Err(s.err(
                "packing",
                "give either 'packing' or [particles.generate], not both",
            ))
        }
        (None, None) => {
            return Err(s.err(
                "packing",
                "missing: give 'packing' (a file) or a [particles.generate] table",
            ))
        }
        (Some(p), None) => ParticleSource::Packing(resolve_packing(s, p, base)?),
        (None, Some(t)) => ParticleSource::Generate(parse_generate(
            &Section::new(
                s.origin,
                "[particles.generate]".to_owned(),
                t,
                &[
                    "seed",
                    "lo",
                    "hi",
                    "radius_mean",
                    "radius_std",
                    "radius_min",
                    "radius_max",
                    "count",
                ],
            )?,
            domain,
        )?),
    };
    Ok(ParticleSpec {
        source,
        density,
        fixed_types,
    })
}

fn resolve_packing(s: &Section, p: &str, base: &Path) -> Result<PathBuf, SceneError> {
    if p.trim().is_empty() {
        return Err(s.err("packing", "must name a file, found an empty string"));
    }
    let joined = base.join(p);
    let path = std::path::absolute(&joined).map_err(|e| {
        s.err(
            "packing",
            format!("cannot resolve {}: {e}", joined.display()),
        )
    })?;
    if path.exists() && !path.is_file() {
        return Err(s.err(
            "packing",
            format!(
                "{} is not a regular file (a device, FIFO or folder): a packing is a file",
                path.display()
            ),
        ));
    }
    if !path.is_file() {
        return Err(s.err("packing", format!("file not found: {}", path.display())));
    }
    Ok(path)
}

fn parse_generate(s: &Section, domain: &DomainSpec) -> Result<GenerateSpec, SceneError> {
    let seed = s.int_opt("seed", 0, u64::MAX)?.unwrap_or(1);
    let lo = s.vec3_opt("lo")?.unwrap_or(domain.lo);
    let hi = s.vec3_opt("hi")?.unwrap_or(domain.hi);
    for k in 0..3 {
        if lo[k] >= hi[k] {
            return Err(s.err(
                "hi",
                format!(
                    "must be greater than lo on every axis ({}: lo = {}, hi = {})",
                    AXES[k], lo[k], hi[k]
                ),
            ));
        }
        if lo[k] < domain.lo[k] || hi[k] > domain.hi[k] {
            let key = if lo[k] < domain.lo[k] { "lo" } else { "hi" };
            return Err(s.err(
                key,
                format!(
                    "region outside the domain on axis {} (region {} .. {}, domain {} .. {})",
                    AXES[k], lo[k], hi[k], domain.lo[k], domain.hi[k]
                ),
            ));
        }
    }
    let radius_min = s.positive("radius_min", s.f64_opt("radius_min")?.unwrap_or(0.032))?;
    let radius_max = s.positive("radius_max", s.f64_opt("radius_max")?.unwrap_or(0.048))?;
    if radius_min > radius_max {
        return Err(s.err(
            "radius_min",
            format!("radius_min > radius_max ({radius_min} > {radius_max})"),
        ));
    }
    let radius_mean = s.f64_opt("radius_mean")?.unwrap_or(0.040);
    if !(radius_min..=radius_max).contains(&radius_mean) {
        return Err(s.err(
            "radius_mean",
            format!("must lie in [radius_min, radius_max] = [{radius_min}, {radius_max}], found {radius_mean}"),
        ));
    }
    let radius_std = s.non_negative("radius_std", s.f64_opt("radius_std")?.unwrap_or(0.004))?;
    let count = match s.int_opt("count", 1, u64::MAX)? {
        Some(c) => Some(usize::try_from(c).map_err(|_| s.err("count", format!("too large: {c}")))?),
        None => None,
    };
    Ok(GenerateSpec {
        seed,
        lo,
        hi,
        radius_mean,
        radius_std,
        radius_min,
        radius_max,
        count,
    })
}

pub(crate) const CONTACT_KEYS: &[&str] = &[
    "law",
    "kn",
    "kt",
    "gamma_n",
    "gamma_t",
    "modulus",
    "stiffness_ratio",
    "damping_normal",
    "damping_shear",
    "mu",
    "sigma_coh",
];

/// The bond overrides of `[contact]` (valid only with `sigma_coh > 0`).
pub(crate) const BOND_KEYS: &[&str] = &[
    "bond_modulus",
    "bond_stiffness_ratio",
    "bond_radius_multiplier",
    "bond_moment_factor",
    "bond_tensile_strength",
    "bond_cohesion",
    "bond_friction_angle",
    "bond_reform",
    "bond_walls",
];

const HOOKE_KEYS: &[&str] = &["kn", "kt", "gamma_n", "gamma_t", "mu"];

const LINEAR_KEYS: &[&str] = &[
    "modulus",
    "stiffness_ratio",
    "damping_normal",
    "damping_shear",
    "mu",
];

pub(crate) fn parse_contact(s: &Section) -> Result<ContactSpec, SceneError> {
    let law = s
        .str_opt("law")?
        .ok_or_else(|| s.err("law", "missing (required): \"hooke\" or \"linear\""))?;
    let (own, other, other_name) = match law {
        "hooke" => (HOOKE_KEYS, LINEAR_KEYS, "linear"),
        "linear" => (LINEAR_KEYS, HOOKE_KEYS, "hooke"),
        _ => {
            return Err(s.err(
                "law",
                format!("unknown law \"{law}\" (expected \"hooke\" or \"linear\")"),
            ))
        }
    };
    if let Some(key) = other.iter().find(|k| !own.contains(k) && s.has(k)) {
        return Err(s.err(
            key,
            format!("not a key of law \"{law}\" (it belongs to law \"{other_name}\")"),
        ));
    }
    let mu = s.non_negative("mu", s.f64_req("mu")?)?;
    if law == "hooke" {
        let kn = s.positive("kn", s.f64_req("kn")?)?;
        let kt = s.non_negative("kt", s.f64_opt("kt")?.unwrap_or(kn * 2.0 / 7.0))?;
        let gamma_n = s.non_negative("gamma_n", s.f64_req("gamma_n")?)?;
        let gamma_t = s.non_negative("gamma_t", s.f64_opt("gamma_t")?.unwrap_or(0.5 * gamma_n))?;
        Ok(ContactSpec::Hooke {
            kn,
            kt,
            gamma_n,
            gamma_t,
            mu,
        })
    } else {
        let modulus = s.positive("modulus", s.f64_req("modulus")?)?;
        let stiffness_ratio = s.positive(
            "stiffness_ratio",
            s.f64_opt("stiffness_ratio")?.unwrap_or(2.5),
        )?;
        let damping_normal = s.non_negative(
            "damping_normal",
            s.f64_opt("damping_normal")?.unwrap_or(0.1),
        )?;
        let damping_shear =
            s.non_negative("damping_shear", s.f64_opt("damping_shear")?.unwrap_or(0.1))?;
        Ok(ContactSpec::Linear {
            modulus,
            stiffness_ratio,
            damping_normal,
            damping_shear,
            mu,
        })
    }
}

/// The parallel bond from `[contact]`: `sigma_coh` (Pa) switches it on and sets tensile
/// strength = cohesion = `sigma_coh`; the `bond_*` keys override each value.
pub(crate) fn parse_bond(s: &Section) -> Result<Option<BondSpec>, SceneError> {
    let sigma = s.f64_opt("sigma_coh")?.unwrap_or(0.0);
    let sigma = s.non_negative("sigma_coh", sigma)?;
    if sigma == 0.0 {
        if let Some(key) = BOND_KEYS.iter().find(|k| s.has(k)) {
            return Err(s.err(key, "needs cohesion: set sigma_coh > 0"));
        }
        return Ok(None);
    }
    let opt_positive = |key: &str| -> Result<Option<f64>, SceneError> {
        s.f64_opt(key)?.map(|x| s.positive(key, x)).transpose()
    };
    let reform = match s.str_opt("bond_reform")?.unwrap_or("after-separation") {
        "after-separation" => BondReform::AfterSeparation,
        "never" => BondReform::Never,
        other => {
            return Err(s.err(
                "bond_reform",
                format!("unknown rule \"{other}\" (expected \"after-separation\" or \"never\")"),
            ))
        }
    };
    let friction_deg = s.non_negative(
        "bond_friction_angle",
        s.f64_opt("bond_friction_angle")?.unwrap_or(0.0),
    )?;
    if friction_deg >= 90.0 {
        return Err(s.err(
            "bond_friction_angle",
            format!("must be below 90 degrees, found {friction_deg}"),
        ));
    }
    Ok(Some(BondSpec {
        modulus: opt_positive("bond_modulus")?,
        stiffness_ratio: opt_positive("bond_stiffness_ratio")?,
        radius_multiplier: opt_positive("bond_radius_multiplier")?.unwrap_or(1.0),
        moment_factor: s.non_negative(
            "bond_moment_factor",
            s.f64_opt("bond_moment_factor")?.unwrap_or(1.0),
        )?,
        tensile_strength: opt_positive("bond_tensile_strength")?.unwrap_or(sigma),
        cohesion: opt_positive("bond_cohesion")?.unwrap_or(sigma),
        friction_angle_deg: friction_deg,
        reform,
        walls: s.bool_opt("bond_walls")?.unwrap_or(false),
    }))
}

pub(crate) fn parse_run(s: &Section) -> Result<RunSpec, SceneError> {
    let dt = s.positive("dt", s.f64_req("dt")?)?;
    run_spec(
        s,
        dt,
        RunDefaults {
            skin_ratio: 0.4,
            max_overlap_ratio: 0.5,
            overlap: OverlapSpec::Stop,
        },
    )
}

/// The defaults of a `[run]` section that differ between kinds of scene.
pub(crate) struct RunDefaults {
    /// Neighbour skin over the mean radius.
    pub skin_ratio: f64,
    /// Overlap guard over the smaller radius.
    pub max_overlap_ratio: f64,
    /// What large overlaps do.
    pub overlap: OverlapSpec,
}

/// Every `[run]` key but the time step (`dt`, s, given by the caller).
pub(crate) fn run_spec(s: &Section, dt: f64, d: RunDefaults) -> Result<RunSpec, SceneError> {
    let gravity = s.vec3_opt("gravity")?.unwrap_or([0.0, 0.0, -9.81]);
    let steps = s.int_opt("steps", 1, u64::MAX)?;
    let duration = match s.f64_opt("duration")? {
        Some(d) => Some(s.positive("duration", d)?),
        None => None,
    };
    if steps.is_some() && duration.is_some() {
        return Err(s.err("duration", "give either steps or duration, not both"));
    }
    let skin_ratio = s.positive(
        "skin_ratio",
        s.f64_opt("skin_ratio")?.unwrap_or(d.skin_ratio),
    )?;
    if skin_ratio > MAX_SKIN_RATIO {
        return Err(s.err(
            "skin_ratio",
            format!(
                "must be at most {} (mean radii), found {skin_ratio}: a particle may then move \
                 {} radii between list rebuilds, and a larger skin only grows the pair table \
                 (with the cube of 2 + skin_ratio)",
                MAX_SKIN_RATIO,
                0.5 * MAX_SKIN_RATIO
            ),
        ));
    }
    let pairs_per_particle = s.int_opt("pairs_per_particle", 1, MAX_PAIRS_PER_PARTICLE)?;
    let dt_safety = s.positive(
        "dt_safety",
        s.f64_opt("dt_safety")?
            .unwrap_or(sionne_kernel::DEFAULT_DT_SAFETY),
    )?;
    let max_overlap_ratio = s
        .f64_opt("max_overlap_ratio")?
        .unwrap_or(d.max_overlap_ratio);
    if !(max_overlap_ratio > 0.0 && max_overlap_ratio <= 1.0) {
        return Err(s.err(
            "max_overlap_ratio",
            format!("must be in (0, 1], found {max_overlap_ratio}"),
        ));
    }
    let overlap = match s.str_opt("overlap")? {
        None => d.overlap,
        Some("stop") => OverlapSpec::Stop,
        Some("measure") => OverlapSpec::Measure,
        Some(other) => {
            return Err(s.err(
                "overlap",
                format!("unknown policy \"{other}\" (expected \"stop\" or \"measure\")"),
            ))
        }
    };
    Ok(RunSpec {
        dt,
        gravity,
        steps,
        duration,
        skin_ratio,
        dt_safety,
        max_overlap_ratio,
        overlap,
        pairs_per_particle,
    })
}

pub(crate) fn parse_walls(top: &Section, domain: &DomainSpec) -> Result<Vec<WallSpec>, SceneError> {
    let items = match top.table.get("wall") {
        None => return Ok(Vec::new()),
        Some(Value::Array(a)) => a,
        Some(v) => return Err(top.wrong_type("wall", "an array of tables ([[wall]])", v)),
    };
    // Tolerance for "the same plane": relative to the domain size.
    let extent = (0..3)
        .map(|k| domain.hi[k] - domain.lo[k])
        .fold(0.0, f64::max);
    let tol = 1e-9 * extent;
    let mut walls: Vec<WallSpec> = Vec::with_capacity(items.len());
    for (i, item) in items.iter().enumerate() {
        let Value::Table(t) = item else {
            return Err(top.wrong_type("wall", "an array of tables ([[wall]])", item));
        };
        let s = Section::new(
            top.origin,
            format!("[[wall]] #{}", i + 1),
            t,
            &["point", "normal", "velocity"],
        )?;
        let point = s.vec3_req("point")?;
        let raw = s.vec3_req("normal")?;
        let len = (raw[0] * raw[0] + raw[1] * raw[1] + raw[2] * raw[2]).sqrt();
        if !(len > 0.0 && len.is_finite()) {
            return Err(s.err("normal", "must not be zero"));
        }
        let normal = raw.map(|c| c / len);
        if let Some(k) = (0..3).find(|&k| domain.periodic[k] && normal[k].abs() > 1e-12) {
            return Err(s.err(
                "normal",
                format!(
                    "has a component along periodic axis {}; a wall must be parallel to \
                     every periodic axis",
                    AXES[k]
                ),
            ));
        }
        let velocity = s.vec3_opt("velocity")?.unwrap_or([0.0; 3]);
        let wall = WallSpec {
            point,
            normal,
            velocity,
        };
        if domain.floor {
            let floor = WallSpec {
                point: domain.lo,
                normal: [0.0, 0.0, 1.0],
                velocity: [0.0; 3],
            };
            if same_plane(&wall, &floor, tol) {
                return Err(s.err(
                    "point",
                    "overlapping walls: its plane coincides with the floor (z = lo.z)",
                ));
            }
        }
        if let Some(j) = walls.iter().position(|w| same_plane(&wall, w, tol)) {
            return Err(s.err(
                "point",
                format!(
                    "overlapping walls: its plane coincides with [[wall]] #{}",
                    j + 1
                ),
            ));
        }
        walls.push(wall);
    }
    Ok(walls)
}

/// Whether two walls (unit normals) lie in the same plane, either orientation.
fn same_plane(a: &WallSpec, b: &WallSpec, tol: f64) -> bool {
    let (n, m) = (a.normal, b.normal);
    let cross = [
        n[1] * m[2] - n[2] * m[1],
        n[2] * m[0] - n[0] * m[2],
        n[0] * m[1] - n[1] * m[0],
    ];
    let parallel = cross.iter().all(|c| c.abs() < 1e-9);
    let offset: f64 = (0..3).map(|k| (a.point[k] - b.point[k]) * m[k]).sum();
    parallel && offset.abs() <= tol
}
