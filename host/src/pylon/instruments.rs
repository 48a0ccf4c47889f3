//! The pylon's instruments during the flow: pressure cells, the load on the whole
//! upstream face (and in 1 m height bands) and velocity probes read at the sampling rate,
//! their statistics over the window after the start time (over each half of it too, to
//! tell a steady load from a drifting one, and the standard error of each mean), and the
//! reference diagnostics of the undisturbed flow (σzz at mid-depth, bulk density).
//!
//! **Standard error of a window mean** ([`Windowed::se`]): the larger of two estimates,
//! - the batch-means SE over [`FACE_LOAD_BATCHES`] batches ([`Windowed::batch_se`]), and
//! - the autocorrelation-time SE, std·√(2τ/n) ([`Windowed::tau_se`]), τ the integrated
//!   autocorrelation time in samples, τ = 1/2 + Σ_{k=1}^{M} ρ_k, ρ_k the sample
//!   autocorrelation at lag k and M Sokal's automatic window (the smallest M with
//!   M ≥ [`SOKAL_WINDOW`]·τ(M), at most n/2 lags).
//!
//! Batch means alone are right only when a batch outlasts the correlation: on a mini run
//! (212 samples at 1 kHz, batches of 13 ms) the cells' τ is 5–28 samples, so a batch is
//! mostly shorter than 2τ and the batch-means SE came out 1.1–2.3× too small
//! (docs/where-the-method-fails.md, "What the within-run SE misses"). Neither estimate
//! holds a deterministic trend apart from noise: a window whose load drifts has an SE that
//! includes the drift (the steadiness test of the halves says which).

use super::error::FlowError;
use super::force_field::ForceField;
use super::{geometry, PylonScene};
use crate::output::summary::FACE_LOAD_BATCHES;
use sionne_kernel::{Params, PressureCell, ProbeReading, Real, Region, VelocityProbe, World};

/// Sokal's window factor c of [`Windowed::integrated_time`]: the autocorrelation is summed
/// over the smallest window M ≥ c·τ (c = 5 keeps the truncation bias below e⁻⁵ of τ for an
/// exponential decay, with a noise that grows as √(M/n)).
pub const SOKAL_WINDOW: f64 = 5.0;

/// Height of a band of the upstream face's load, m.
pub const FACE_BAND_M: f64 = 1.0;

/// Running mean and standard deviation (Welford).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Stats {
    /// Samples.
    pub n: u64,
    mean: f64,
    m2: f64,
}

impl Stats {
    /// Add a sample.
    pub fn add(&mut self, x: f64) {
        self.n += 1;
        let d = x - self.mean;
        self.mean += d / self.n as f64;
        self.m2 += d * (x - self.mean);
    }

    /// Mean (`None` without samples: not measured).
    #[must_use]
    pub fn mean(&self) -> Option<f64> {
        (self.n > 0).then_some(self.mean)
    }

    /// Population standard deviation (`None` without samples; 0 for one sample).
    #[must_use]
    pub fn std(&self) -> Option<f64> {
        match self.n {
            0 => None,
            1 => Some(0.0),
            n => Some((self.m2 / n as f64).sqrt()),
        }
    }
}

/// A quantity sampled over the window: its statistics over the whole window and each
/// half, and the series in time order for the batch-means standard error.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Windowed {
    /// Over the whole window.
    pub all: Stats,
    /// Over the window's first and second halves in time.
    pub halves: [Stats; 2],
    series: Vec<f64>,
}

impl Windowed {
    /// Add a sample of half `half` (0 or 1).
    pub fn add(&mut self, x: f64, half: usize) {
        self.all.add(x);
        self.halves[half.min(1)].add(x);
        self.series.push(x);
    }

    /// The batch-means standard error of the mean: the series in `batches` consecutive
    /// batches of equal length (the remainder dropped from the end), the standard
    /// deviation of their means over √batches (`None` with fewer than two samples per
    /// batch or fewer than two batches).
    #[must_use]
    pub fn batch_se(&self, batches: usize) -> Option<f64> {
        let len = self.series.len().checked_div(batches)?;
        if len < 2 || batches < 2 {
            return None;
        }
        let mut means = Stats::default();
        for batch in self.series.chunks_exact(len).take(batches) {
            means.add(batch.iter().sum::<f64>() / len as f64);
        }
        let b = batches as f64;
        // The sample variance of the batch means (population m2 rescaled to b − 1).
        let var = means.std()?.powi(2) * b / (b - 1.0);
        Some((var / b).sqrt())
    }

    /// The integrated autocorrelation time of the series, samples (module docs): at least
    /// 1/2 (uncorrelated), `None` with fewer than two samples; 1/2 for a constant series.
    #[must_use]
    pub fn integrated_time(&self) -> Option<f64> {
        integrated_time(&self.series)
    }

    /// The autocorrelation-time standard error of the mean, std·√(2τ/n) with the effective
    /// samples n/(2τ) at least 1 (`None` with fewer than two samples).
    #[must_use]
    pub fn tau_se(&self) -> Option<f64> {
        let tau = self.integrated_time()?;
        let n = self.series.len() as f64;
        let std = self.all.std()?;
        Some(std / (n / (2.0 * tau)).max(1.0).sqrt())
    }

    /// The standard error of the window mean: the larger of [`Windowed::batch_se`] over
    /// [`FACE_LOAD_BATCHES`] batches and [`Windowed::tau_se`] (module docs); `None` when
    /// neither is defined.
    #[must_use]
    pub fn se(&self) -> Option<f64> {
        match (self.batch_se(FACE_LOAD_BATCHES), self.tau_se()) {
            (Some(a), Some(b)) => Some(a.max(b)),
            (a, b) => a.or(b),
        }
    }
}

/// The integrated autocorrelation time of `x` in samples, τ = 1/2 + Σ_{k=1}^{M} ρ_k with
/// Sokal's automatic window M (module docs); `None` with fewer than two samples.
fn integrated_time(x: &[f64]) -> Option<f64> {
    let n = x.len();
    if n < 2 {
        return None;
    }
    let mean = x.iter().sum::<f64>() / n as f64;
    let d: Vec<f64> = x.iter().map(|v| v - mean).collect();
    let c0 = d.iter().map(|v| v * v).sum::<f64>();
    if c0 <= 0.0 {
        return Some(0.5);
    }
    let mut tau = 0.5;
    for lag in 1..=n / 2 {
        let c: f64 = d[..n - lag].iter().zip(&d[lag..]).map(|(a, b)| a * b).sum();
        tau += c / c0;
        if lag as f64 >= SOKAL_WINDOW * tau {
            break;
        }
    }
    Some(tau.max(0.5))
}

/// One sampling instant's readings.
#[derive(Clone, Debug, PartialEq)]
pub struct Reading {
    /// Simulated time since the flow started, s.
    pub time_s: f64,
    /// Step of the flow phase.
    pub step: u64,
    /// Pressure of each cell, Pa.
    pub pressure_pa: Vec<f64>,
    /// Each probe's reading.
    pub velocity: Vec<ProbeReading>,
    /// The upstream face's pressure: its streamwise load over the projected area, Pa.
    pub face_pa: f64,
    /// The face's pressure per [`FACE_BAND_M`] height band from the floor up, Pa.
    pub face_bands_pa: Vec<f64>,
}

/// The instruments and their statistics.
pub struct Instruments {
    /// Heights of the cells (and probes), m.
    pub heights: Vec<f64>,
    cells: Vec<PressureCell>,
    probes: Vec<VelocityProbe>,
    /// The pylon's index in the wall table.
    pylon: u8,
    /// The face's projected area: pylon width × flow height, m².
    pub face_area_m2: f64,
    /// The pylon's width, m (a band's projected area over its height).
    face_width_m: f64,
    /// Steps between samples.
    pub sample_every: u64,
    diagnostics_every: u64,
    start_s: f64,
    /// Where the window splits into its halves: midway from the start time to the end of
    /// the flow, s since the flow started.
    mid_s: f64,
    /// Pressure statistics per cell, Pa.
    pub pressure: Vec<Windowed>,
    /// The cells' depth average at each sample (the mean over the cells), Pa: its window
    /// mean is p̄, and its SE holds the cells' covariance.
    pub depth_average: Windowed,
    /// The upstream face's pressure, Pa.
    pub face: Windowed,
    /// The face's pressure per height band, bottom up, Pa.
    pub face_bands: Vec<Windowed>,
    /// Velocity statistics per probe over the samples in which it held particles, m/s.
    pub velocity: Vec<Stats>,
    /// Samples in which a probe was empty, per probe.
    pub empty_probe: Vec<u64>,
    /// Mean streamwise velocity of the approach flow per cell height (the
    /// [`geometry::approach_probes`]), over the diagnostic samples that found particles, m/s.
    pub approach_velocity: Vec<Stats>,
    /// σzz at mid-depth in the reference region, Pa.
    pub sigma_zz: Stats,
    /// Bulk density at mid-depth in the reference region, kg/m³.
    pub bulk_density: Stats,
    /// The contact-force field in front of the pylon (None without room for it).
    pub force_field: Option<ForceField>,
    pressure_now: Vec<f64>,
    face_now: Vec<f64>,
    velocity_now: Vec<ProbeReading>,
    approach_now: Vec<ProbeReading>,
}

impl Instruments {
    /// The scene's instruments on wall `pylon`, for time step `dt` (s) and a flow of
    /// `duration` (s).
    #[must_use]
    pub fn new(ps: &PylonScene, pylon: usize, dt: f64, duration: f64) -> Instruments {
        let heights = geometry::cell_heights(ps);
        let n = heights.len();
        // Bands to the first whole metre above the flow height, and one more for the run-up.
        let bands = (ps.flow.height / FACE_BAND_M).ceil().max(0.0) as usize + 1;
        let every = |rate: f64| ((1.0 / (rate * dt)).round() as u64).max(1);
        Instruments {
            cells: geometry::cells(ps, pylon),
            probes: geometry::probes(ps),
            pylon: u8::try_from(pylon).unwrap_or(u8::MAX),
            face_area_m2: ps.pylon.width * ps.flow.height,
            face_width_m: ps.pylon.width,
            sample_every: every(ps.sensors.rate),
            diagnostics_every: every(ps.sensors.diagnostics_rate),
            start_s: ps.sensors.start,
            mid_s: ps.sensors.start + 0.5 * (duration - ps.sensors.start).max(0.0),
            pressure: vec![Windowed::default(); n],
            depth_average: Windowed::default(),
            face: Windowed::default(),
            face_bands: vec![Windowed::default(); bands],
            velocity: vec![Stats::default(); n],
            empty_probe: vec![0; n],
            approach_velocity: vec![Stats::default(); n],
            sigma_zz: Stats::default(),
            bulk_density: Stats::default(),
            force_field: ForceField::new(ps, duration),
            pressure_now: vec![0.0; n],
            face_now: vec![0.0; bands],
            velocity_now: vec![ProbeReading::default(); n],
            approach_now: Vec::new(),
            heights,
        }
    }

    /// Read the instruments after flow step `step` (time `time_s` since the flow start)
    /// when it is a sampling step; statistics only from the start time on.
    ///
    /// # Errors
    ///
    /// A kernel error reading the cells (a bad cell definition) or the force field.
    pub fn after_step(
        &mut self,
        world: &World<'_>,
        params: &Params,
        ps: &PylonScene,
        step: u64,
        time_s: f64,
    ) -> Result<Option<Reading>, FlowError> {
        let counted = time_s >= self.start_s - 1e-12;
        if counted && step % self.diagnostics_every == 0 {
            self.diagnose(world, params, ps, time_s);
            if let Some(field) = self.force_field.as_mut() {
                field.sample(world, params)?;
            }
        }
        if step % self.sample_every != 0 {
            return Ok(None);
        }
        let reading = self.read(world, params, step, time_s)?;
        if counted {
            let half = usize::from(time_s >= self.mid_s);
            for (s, &p) in self.pressure.iter_mut().zip(&self.pressure_now) {
                s.add(p, half);
            }
            if !self.pressure_now.is_empty() {
                let mean = self.pressure_now.iter().sum::<f64>() / self.pressure_now.len() as f64;
                self.depth_average.add(mean, half);
            }
            self.face.add(reading.face_pa, half);
            for (s, &p) in self.face_bands.iter_mut().zip(&reading.face_bands_pa) {
                s.add(p, half);
            }
            for (k, r) in self.velocity_now.iter().enumerate() {
                if r.count > 0 {
                    self.velocity[k].add(r.velocity);
                } else {
                    self.empty_probe[k] += 1;
                }
            }
        }
        Ok(Some(reading))
    }

    /// Read the cells and probes now (flow step `step`, `time_s` s since the flow start)
    /// without adding to the statistics: the step-0 sample of the recording.
    ///
    /// # Errors
    ///
    /// A kernel error reading the cells (a bad cell definition).
    pub fn read(
        &mut self,
        world: &World<'_>,
        params: &Params,
        step: u64,
        time_s: f64,
    ) -> Result<Reading, FlowError> {
        world.cell_pressures(params, &self.cells, &mut self.pressure_now)?;
        world.probe_velocities(&self.probes, &mut self.velocity_now);
        let face_n = world.upstream_face_load(
            params,
            self.pylon,
            0.0,
            FACE_BAND_M as Real,
            &mut self.face_now,
        )?;
        let band_area = self.face_width_m * FACE_BAND_M;
        Ok(Reading {
            time_s,
            step,
            pressure_pa: self.pressure_now.clone(),
            velocity: self.velocity_now.clone(),
            face_pa: face_n / self.face_area_m2,
            face_bands_pa: self.face_now.iter().map(|f| f / band_area).collect(),
        })
    }

    /// σzz and bulk density at mid-depth in the reference region (the half of the width
    /// away from the pylon, over [`geometry::reference_x`], within ±10 % of the flow height
    /// around h/2), and the approach flow's velocity per cell height. The stress box spans
    /// y = 0.75 w … 1.25 w: the width is periodic, so its contact points are the images of
    /// those in the two outer quarters [0, 0.25 w) and [0.75 w, w), the quarters that
    /// the approach probes use.
    fn diagnose(&mut self, world: &World<'_>, params: &Params, ps: &PylonScene, time_s: f64) {
        let (h, w) = (ps.flow.height, ps.flow.width);
        let Some((x0, x1)) = geometry::reference_x(ps, time_s) else {
            return;
        };
        let region = Region::Box {
            lo: [x0, 0.75 * w, 0.4 * h].map(|c| c as Real),
            hi: [x1, 1.25 * w, 0.6 * h].map(|c| c as Real),
        };
        let sigma = world.stress(params, region);
        self.sigma_zz.add(sigma[2][2]);
        let radius = 5.0 * ps.grains.radius_mean;
        let spheres = 3;
        let mut rho = 0.0;
        for k in 0..spheres {
            let x = x0 + (x1 - x0) * (f64::from(k) + 0.5) / f64::from(spheres);
            let center = [x, 0.0, 0.5 * h].map(|c| c as Real);
            rho += world.bulk_density(params, center, radius as Real);
        }
        self.bulk_density.add(rho / f64::from(spheres));
        self.approach(world, ps, (x0, x1));
    }

    /// One sample of the approach velocity per cell height: the count-weighted mean of
    /// its probes.
    /// `x` is the reference region's streamwise extent, m.
    fn approach(&mut self, world: &World<'_>, ps: &PylonScene, x: (f64, f64)) {
        let probes = geometry::approach_probes_over(ps, x);
        let per_height = probes.len() / self.heights.len().max(1);
        if per_height == 0 {
            return;
        }
        self.approach_now
            .resize(probes.len(), ProbeReading::default());
        world.probe_velocities(&probes, &mut self.approach_now);
        for (k, r) in self.approach_now.chunks(per_height).enumerate() {
            let count: u32 = r.iter().map(|p| p.count).sum();
            if count > 0 {
                let sum: f64 = r.iter().map(|p| p.velocity * f64::from(p.count)).sum();
                self.approach_velocity[k].add(sum / f64::from(count));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An AR(1) series x_t = φ·x_{t−1} + e_t, e_t standard normal (splitmix64 and
    /// Box–Muller), started from its stationary distribution.
    fn ar1(phi: f64, n: usize, seed: u64) -> Windowed {
        let mut state = seed;
        let mut uniform = || {
            state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = state;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut normal = || {
            let (u, v) = (uniform().max(1e-300), uniform());
            (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
        };
        let mut x = normal() / (1.0 - phi * phi).sqrt();
        let mut w = Windowed::default();
        for k in 0..n {
            x = phi * x + normal();
            w.add(x, usize::from(2 * k >= n));
        }
        w
    }

    /// The exact variance of the mean of n samples of a stationary AR(1) with unit
    /// innovations: σ²/n·(1 + 2Σ_{k=1}^{n−1}(1 − k/n)φ^k), σ² = 1/(1 − φ²).
    fn exact_variance_of_mean(phi: f64, n: usize) -> f64 {
        let nf = n as f64;
        let sum: f64 = (1..n)
            .map(|k| (1.0 - k as f64 / nf) * phi.powi(k as i32))
            .sum();
        (1.0 + 2.0 * sum) / (1.0 - phi * phi) / nf
    }

    #[test]
    fn the_integrated_time_of_an_ar1_series_is_its_known_one() {
        // τ = (1 + φ)/(2(1 − φ)) = 9.5 samples at φ = 0.9
        let tau = ar1(0.9, 200_000, 7).integrated_time().unwrap();
        assert!((tau - 9.5).abs() < 0.1 * 9.5, "τ = {tau}");
        // uncorrelated samples: τ = 1/2
        let white = ar1(0.0, 50_000, 8).integrated_time().unwrap();
        assert!((white - 0.5).abs() < 0.1, "τ = {white}");
        let mut flat = Windowed::default();
        flat.add(3.0, 0);
        flat.add(3.0, 1);
        assert_eq!(flat.integrated_time(), Some(0.5));
        assert_eq!(Windowed::default().integrated_time(), None);
    }

    #[test]
    fn the_se_of_a_correlated_series_is_right_where_batch_means_fall_short() {
        // φ = 0.97: τ = 32.8 samples; 2048 samples in 16 batches of 128 = 3.9 τ, too
        // short for batch means. Over 100 series, the mean of SE² against the exact
        // variance of the mean: the SE must hold it within 15 %, batch means fall short.
        let (phi, n, series) = (0.97, 2048, 100);
        let exact = exact_variance_of_mean(phi, n);
        let (mut se2, mut batch2) = (0.0, 0.0);
        for seed in 0..series {
            let w = ar1(phi, n, 1000 + seed);
            se2 += w.se().unwrap().powi(2);
            batch2 += w.batch_se(FACE_LOAD_BATCHES).unwrap().powi(2);
        }
        let (se_ratio, batch_ratio) = (se2 / series as f64 / exact, batch2 / series as f64 / exact);
        assert!((se_ratio - 1.0).abs() < 0.15, "SE²/exact = {se_ratio}");
        assert!(batch_ratio < 0.9, "batch-means SE²/exact = {batch_ratio}");
    }
}
