//! From a resolved scene to the kernel's parameters and particles.

use crate::scene::{BondReform, ContactSpec, ParticleInit, Scene};
use sionne_kernel::{
    heapless, Bond, Capacity, ContactLaw, Domain, Params, Real, Reform, Sphere, Wall,
};

/// What the kernel needs to run a scene.
pub struct Built {
    /// Step parameters.
    pub params: Params,
    /// Initial particles, in id order.
    pub spheres: Vec<Sphere>,
    /// Storage capacities sized to the scene.
    pub capacity: Capacity,
}

/// Convert a scene and its particles for the kernel.
pub fn build(scene: &Scene, particles: &[ParticleInit]) -> Result<Built, String> {
    let r3 = |a: [f64; 3]| a.map(|c| c as Real);
    let contact = match scene.contact {
        ContactSpec::Hooke {
            kn,
            kt,
            gamma_n,
            gamma_t,
            mu,
        } => ContactLaw::Hooke {
            kn: kn as Real,
            kt: kt as Real,
            gamma_n: gamma_n as Real,
            gamma_t: gamma_t as Real,
            mu: mu as Real,
        },
        ContactSpec::Linear {
            modulus,
            stiffness_ratio,
            damping_normal,
            damping_shear,
            mu,
        } => ContactLaw::Linear {
            modulus: modulus as Real,
            stiffness_ratio: stiffness_ratio as Real,
            damping_normal: damping_normal as Real,
            damping_shear: damping_shear as Real,
            mu: mu as Real,
        },
    };
    let mut walls = heapless::Vec::<Wall, { sionne_kernel::MAX_WALLS }>::new();
    let too_many = || {
        format!(
            "{}: more than {} walls",
            scene.origin,
            sionne_kernel::MAX_WALLS
        )
    };
    if scene.domain.floor {
        walls
            .push(Wall::floor(scene.domain.lo[2] as Real))
            .map_err(|_| too_many())?;
    }
    for w in &scene.walls {
        walls
            .push(Wall::plane(r3(w.point), r3(w.normal)).moving(r3(w.velocity)))
            .map_err(|_| too_many())?;
    }
    let mean_radius = if particles.is_empty() {
        0.04
    } else {
        particles.iter().map(|p| p.radius).sum::<f64>() / particles.len() as f64
    };
    let params = Params {
        dt: scene.run.dt as Real,
        gravity: r3(scene.run.gravity),
        contact,
        domain: Domain {
            lo: r3(scene.domain.lo),
            hi: r3(scene.domain.hi),
            periodic: scene.domain.periodic,
        },
        skin: (scene.run.skin_ratio * mean_radius) as Real,
        dt_safety: scene.run.dt_safety as Real,
        max_overlap_ratio: scene.run.max_overlap_ratio as Real,
        walls,
        forcing: None,
        ramp_time: 0.0,
        bond: scene.bond.as_ref().map(|b| Bond {
            modulus: b.modulus.map(|e| e as Real),
            stiffness_ratio: b.stiffness_ratio.map(|k| k as Real),
            radius_multiplier: b.radius_multiplier as Real,
            moment_factor: b.moment_factor as Real,
            tensile_strength: b.tensile_strength as Real,
            cohesion: b.cohesion as Real,
            friction_angle: b.friction_angle_deg.to_radians() as Real,
            reform: match b.reform {
                BondReform::AfterSeparation => Reform::AfterSeparation,
                BondReform::Never => Reform::Never,
            },
            walls: b.walls,
        }),
    };
    let spheres = particles
        .iter()
        .map(|p| Sphere {
            position: r3(p.position),
            velocity: r3(p.velocity),
            omega: r3(p.omega),
            radius: p.radius as Real,
            density: p.density.unwrap_or(scene.particles.density) as Real,
            fixed: scene.particles.fixed_types.contains(&p.kind),
        })
        .collect();
    let mut capacity = Capacity::for_particles(particles.len(), params.walls.len());
    capacity.bonds = params.bond.is_some();
    if capacity.bonds {
        // Bonded pairs stay listed up to the bond's breaking stretch: more pairs in reach.
        capacity.pairs = particles.len() * 16 + 64;
    }
    // The grid spans the domain's periodic axes and at most the domain on the others.
    let r_max = particles.iter().map(|p| p.radius).fold(0.0, f64::max);
    let cutoff = 2.0 * r_max + f64::from(params.skin);
    let cells: f64 = (0..3)
        .map(|a| ((scene.domain.hi[a] - scene.domain.lo[a]) / cutoff).floor() + 1.0)
        .product();
    capacity.cells = capacity.cells.max(cells.min(1e9) as usize);
    Ok(Built {
        params,
        spheres,
        capacity,
    })
}
