//! Bench support: dense packings of a chosen size, ready to step.

use sionne_kernel::{heapless, Capacity, ContactLaw, Domain, Params, Real, Sphere, Wall};

/// A dense, slightly compressed simple-cubic packing of about `n` spheres (r 32–48 mm,
/// every neighbour in contact) in a box periodic in x and y on a floor, with the bed
/// scene's hooke contact; returns the spheres and the parameters.
pub fn dense_bed(n: usize) -> (Vec<Sphere>, Params, Capacity) {
    let r_max: f64 = 0.048;
    let spacing = 2.0 * 0.040 * 0.99;
    let layers = 12usize;
    let per_side = ((n / layers) as f64).sqrt().ceil() as usize;
    let side = per_side as f64 * spacing;
    let mut spheres = Vec::with_capacity(per_side * per_side * layers);
    let mut seed = 0x5eed_u64;
    for k in 0..layers {
        for j in 0..per_side {
            for i in 0..per_side {
                seed = seed
                    .wrapping_mul(6_364_136_223_846_793_005)
                    .wrapping_add(1_442_695_040_888_963_407);
                let u = (seed >> 11) as f64 / (1u64 << 53) as f64;
                let r = 0.036 + 0.008 * u;
                let x = [
                    (i as f64 + 0.5) * spacing,
                    (j as f64 + 0.5) * spacing,
                    r_max + k as f64 * spacing,
                ];
                spheres.push(Sphere::at_rest(x.map(|c| c as Real), r as Real, 500.0));
            }
        }
    }
    let mut walls = heapless::Vec::new();
    let _ = walls.push(Wall::floor(0.0));
    let params = Params {
        dt: 1e-4,
        gravity: [0.0, 0.0, -9.81],
        contact: ContactLaw::Hooke {
            kn: 6283.0,
            kt: 2513.0,
            gamma_n: 20.0,
            gamma_t: 10.0,
            mu: 0.5,
        },
        domain: Domain {
            lo: [0.0; 3],
            hi: [
                side as Real,
                side as Real,
                (layers as f64 * spacing + 1.0) as Real,
            ],
            periodic: [true, true, false],
        },
        walls,
        skin: 0.016,
        dt_safety: 0.2,
        max_overlap_ratio: 0.5,
        overlap: sionne_kernel::OverlapPolicy::Stop,
        bond: None,
        forcing: None,
        ramp_time: 0.0,
    };
    let capacity = Capacity::for_particles(spheres.len(), 1);
    (spheres, params, capacity)
}
