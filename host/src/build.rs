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
    capacity.pairs = pair_capacity(
        particles.len(),
        scene.run.skin_ratio,
        capacity.bonds,
        capacity.pairs,
    );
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

/// Pair-table capacity for `particles` with a neighbour skin of `skin_ratio` mean radii,
/// at least `floor`. The pairs in reach grow with the cube of the reach 2r̄ + skin: a
/// packing near random close packing (φ ≈ 0.64) has φ·((2r̄ + skin)/r̄)³ neighbour
/// centres within it, half as many pairs per particle; bonded pairs stay listed up to the
/// bond's breaking stretch, so a cohesive run keeps at least 16 per particle.
#[must_use]
pub fn pair_capacity(particles: usize, skin_ratio: f64, bonds: bool, floor: usize) -> usize {
    let reach = 2.0 + skin_ratio.max(0.0);
    let per_particle = (0.5 * 0.64 * reach * reach * reach).ceil() as usize;
    let per_particle = if bonds {
        per_particle.max(16)
    } else {
        per_particle
    };
    floor.max(particles * per_particle + 64)
}

#[cfg(test)]
mod tests {
    use super::pair_capacity;

    #[test]
    fn pair_capacity_grows_with_the_skin() {
        // Measured: a pylon tile of 5 061 settling particles with skin_ratio 2 had 81 046
        // pairs in reach (16.0 per particle), over the 8 per particle of the default.
        assert!(pair_capacity(5061, 2.0, false, 0) >= 81_046);
        // The defaults are kept where they were enough: 8 (+64) per particle at the bed's
        // skin 0.4, 16 with bonds.
        assert_eq!(
            pair_capacity(1000, 0.4, false, 8 * 1000 + 64),
            8 * 1000 + 64
        );
        assert_eq!(pair_capacity(1000, 1.0, true, 0), 16 * 1000 + 64);
    }
}
