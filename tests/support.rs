//! Shared helpers of the integration tests: a small scene builder over the kernel, and a
//! scratch folder.

use sionne_host::arena::Arena;
use sionne_kernel::{heapless, Capacity, ContactLaw, Domain, Params, Real, Wall};

/// Hooke parameters with the given normal stiffness and damping.
pub fn hooke(kn: Real, kt: Real, gamma_n: Real, gamma_t: Real, mu: Real) -> ContactLaw {
    ContactLaw::Hooke {
        kn,
        kt,
        gamma_n,
        gamma_t,
        mu,
    }
}

/// Parameters in a closed box `[0, size]³` with no walls and no gravity.
pub fn params(contact: ContactLaw, dt: Real, size: Real) -> Params {
    Params {
        dt,
        gravity: [0.0; 3],
        contact,
        domain: Domain {
            lo: [0.0; 3],
            hi: [size; 3],
            periodic: [false; 3],
        },
        walls: heapless::Vec::new(),
        skin: 0.01,
        dt_safety: 0.5,
        max_overlap_ratio: 0.5,
        overlap: sionne_kernel::OverlapPolicy::Stop,
        bond: None,
        forcing: None,
        ramp_time: 0.0,
    }
}

/// Add a wall to the parameters.
pub fn with_wall(mut p: Params, wall: Wall) -> Params {
    p.walls.push(wall).expect("wall table");
    p
}

/// Storage for a few particles.
pub fn small_arena(particles: usize) -> Arena {
    Arena::new(Capacity::for_particles(particles, 3))
}

/// A tiny deterministic PRNG (SplitMix64) for test set-ups.
pub struct Rng(pub u64);

impl Rng {
    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Spheres on a cubic lattice of spacing `spacing` filling `[lo, hi)`, radii uniform in
/// `[r_min, r_max]`, velocities uniform in `±v` per component.
pub fn lattice_gas(
    lo: [f64; 3],
    hi: [f64; 3],
    spacing: f64,
    r: (f64, f64),
    v: f64,
    seed: u64,
) -> Vec<sionne_kernel::Sphere> {
    let mut rng = Rng(seed);
    let n = |a: usize| ((hi[a] - lo[a]) / spacing).floor() as usize;
    let mut out = Vec::new();
    for k in 0..n(2) {
        for j in 0..n(1) {
            for i in 0..n(0) {
                let c = |a: usize, m: usize| (lo[a] + (m as f64 + 0.5) * spacing) as Real;
                let mut vel = [0.0 as Real; 3];
                for x in &mut vel {
                    *x = rng.uniform(-v, v) as Real;
                }
                let radius = rng.uniform(r.0, r.1) as Real;
                out.push(sionne_kernel::Sphere {
                    velocity: vel,
                    ..sionne_kernel::Sphere::at_rest([c(0, i), c(1, j), c(2, k)], radius, 500.0)
                });
            }
        }
    }
    out
}

/// A scratch folder under the system temp dir, unique per test, removed on drop.
pub struct Scratch(pub std::path::PathBuf);

impl Scratch {
    /// A new empty folder, named after the test.
    pub fn new(name: &str) -> Scratch {
        use std::sync::atomic::{AtomicUsize, Ordering};
        static NEXT: AtomicUsize = AtomicUsize::new(0);
        let k = NEXT.fetch_add(1, Ordering::Relaxed);
        let dir =
            std::env::temp_dir().join(format!("sionne-test-{}-{k}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("create scratch dir");
        Scratch(dir)
    }

    /// A path in the folder.
    pub fn path(&self, file: &str) -> std::path::PathBuf {
        self.0.join(file)
    }

    /// Write `text` to `file` in the folder; returns its path.
    pub fn write(&self, file: &str, text: &str) -> std::path::PathBuf {
        let p = self.path(file);
        std::fs::write(&p, text).expect("write scratch file");
        p
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// The charts of a reference sweep's report (plug flow), `charts/<name>.svg|png`.
pub const PLUG_REFERENCE_CHARTS: &[&str] = &[
    "pressure_velocity_plug",
    "pressure_bond",
    "amplification",
    "standoff_froude",
    "standoff_threshold",
    "force_profile_plug",
    "pressure_profiles_plug",
    "force_chains",
];

/// The `sionne` executable the end-to-end tests run as a subprocess: the one named by the
/// environment variable `SIONNE_TEST_BIN` when it is set (to show a test failing on an
/// older build), else `built`, this build's (what [`sionne_bin!`] passes).
pub fn test_binary(built: &'static str) -> &'static str {
    static CHOSEN: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    CHOSEN.get_or_init(|| match std::env::var("SIONNE_TEST_BIN") {
        Ok(path) if !path.is_empty() => path,
        _ => built.to_owned(),
    })
}

/// The `sionne` executable of the end-to-end tests ([`test_binary`] of this build's
/// `sionne-for-tests`); a macro because `CARGO_BIN_EXE_*` is known only to the test crate.
#[macro_export]
macro_rules! sionne_bin {
    () => {
        $crate::test_binary(env!("CARGO_BIN_EXE_sionne-for-tests"))
    };
}
