//! What the run loop hands to telemetry: every `sample_every` steps (and at step 0) a run
//! status and, for a scene without instruments, the stand-in pressure and velocity samples
//! ([`crate::stand_in`]); a pylon scene hands its cells', probes' and upstream face's
//! readings at the instruments' rate instead ([`Probe::observe_readings`]); every `particles_every` steps
//! a particle frame; every step that broke bonds, a bond event.

use crate::driver::Samples;
use crate::scene::Scene;
use crate::telemetry::{RunInfo, Telemetry, TelemetryOptions};
use sionne_kernel::{Domain, ParticleRecord, RunStatus, StepStats, World};
use std::fmt;
use std::time::Instant;

/// Default steps between samples (`--sample-every`).
pub const DEFAULT_SAMPLE_EVERY: u64 = 100;

/// Telemetry settings of a run.
#[derive(Clone, Debug, PartialEq)]
pub struct ProbeOptions {
    /// Sinks.
    pub telemetry: TelemetryOptions,
    /// Steps between samples and statuses.
    pub sample_every: u64,
}

/// The run loop's telemetry, one of its outputs: the live publishers and the recorder.
pub struct Probe {
    telemetry: Option<Telemetry>,
    /// Whether the scenario has instruments (their readings come in the frames); else the
    /// stand-in samples are sent.
    instruments: bool,
    sample_every: u64,
    particles_every: Option<u64>,
    domain: Domain,
    dt: f64,
    last: Option<(Instant, u64)>,
    frame: Vec<ParticleRecord>,
}

/// The run's description for the recording.
pub fn run_info(scene: &Scene) -> RunInfo {
    RunInfo {
        scene_origin: scene.origin.clone(),
        scene_text: scene.source_text.clone(),
        metadata: vec![
            ("domain".into(), format!("{:?}", scene.domain)),
            ("particles".into(), format!("{:?}", scene.particles)),
            ("contact".into(), format!("{:?}", scene.contact)),
            ("run".into(), format!("{:?}", scene.run)),
            ("walls".into(), format!("{:?}", scene.walls)),
            ("bond".into(), format!("{:?}", scene.bond)),
        ],
        geometry: None,
    }
}

impl Probe {
    /// Open the sinks; Ctrl-C then requests a clean stop ([`crate::interrupt`]).
    /// `instruments`: the scenario hands its own readings (else the stand-in is sent).
    pub fn open(
        opts: &ProbeOptions,
        info: &RunInfo,
        domain: Domain,
        dt: f64,
        instruments: bool,
    ) -> Result<Probe, ProbeError> {
        if opts.sample_every == 0 {
            return Err(ProbeError::Zero("--sample-every"));
        }
        if opts.telemetry.particles_every == Some(0) {
            return Err(ProbeError::Zero("--particles-every"));
        }
        crate::interrupt::install()?;
        Ok(Probe {
            telemetry: Some(Telemetry::open(&opts.telemetry, info).map_err(ProbeError::sink)?),
            instruments,
            sample_every: opts.sample_every,
            particles_every: opts.telemetry.particles_every,
            domain,
            dt,
            last: None,
            frame: Vec::new(),
        })
    }

    /// After the priming evaluation (step 0) and after every step (the stand-in sensor).
    pub fn observe(&mut self, world: &World<'_>, stats: &StepStats) -> Result<(), ProbeError> {
        let step = world.step_count();
        if step % self.sample_every == 0 {
            let (p, u) = crate::stand_in::stand_in_samples(world, &self.domain, self.dt);
            sink(&mut self.telemetry)?
                .pressure(&p)
                .map_err(ProbeError::sink)?;
            sink(&mut self.telemetry)?
                .velocity(&u)
                .map_err(ProbeError::sink)?;
        }
        self.observe_run(world, stats)
    }

    /// After the priming evaluation and every step of a scene with instruments: their
    /// readings when the step sampled them, then as [`Probe::observe`] without the stand-in.
    pub fn observe_readings(
        &mut self,
        world: &World<'_>,
        stats: &StepStats,
        readings: Option<&Samples>,
    ) -> Result<(), ProbeError> {
        if let Some(s) = readings {
            let t = sink(&mut self.telemetry)?;
            t.pressure(&s.pressure).map_err(ProbeError::sink)?;
            t.velocity(&s.velocity).map_err(ProbeError::sink)?;
            t.face_load(&s.face_load).map_err(ProbeError::sink)?;
        }
        self.observe_run(world, stats)
    }

    /// Bond events, the run status and particle frames.
    fn observe_run(&mut self, world: &World<'_>, stats: &StepStats) -> Result<(), ProbeError> {
        let step = world.step_count();
        let time_s = step as f64 * self.dt;
        if stats.bonds_broken > 0 {
            sink(&mut self.telemetry)?
                .bond_breaks(time_s, step, u64::from(stats.bonds_broken))
                .map_err(ProbeError::sink)?;
        }
        if step % self.sample_every == 0 {
            let now = Instant::now();
            let steps_per_s = match self.last {
                Some((t, s)) if step > s => (step - s) as f64 / (now - t).as_secs_f64(),
                _ => 0.0,
            };
            self.last = Some((now, step));
            let (kt, kr) = world.kinetic_energy();
            sink(&mut self.telemetry)?
                .status(&RunStatus {
                    step,
                    time_s,
                    steps_per_s,
                    kinetic_energy_j: kt + kr,
                    contacts: stats.contacts + stats.wall_contacts,
                    bonds: stats.bonds,
                    bonds_broken: world.bond_totals().0,
                    particles: world.len() as u32,
                    pad: 0,
                })
                .map_err(ProbeError::sink)?;
        }
        if self.particles_every.is_some_and(|k| step % k == 0) {
            self.frame.clear();
            for id in 0..world.len() {
                let (Some(x), Some(v), Some(r)) =
                    (world.position(id), world.velocity(id), world.radius(id))
                else {
                    continue;
                };
                self.frame.push(ParticleRecord {
                    position_m: x.map(|c| f64::from(c) as f32),
                    radius_m: f64::from(r) as f32,
                    velocity_mps: v.map(|c| f64::from(c) as f32),
                    id: id as u32,
                });
            }
            sink(&mut self.telemetry)?
                .particles(time_s, step, &self.frame)
                .map_err(ProbeError::sink)?;
        }
        Ok(())
    }

    /// Close the sinks (the recording's summary); later calls do nothing.
    pub fn finish(&mut self) -> Result<(), ProbeError> {
        match self.telemetry.take() {
            Some(t) => t.finish().map_err(ProbeError::sink),
            None => Ok(()),
        }
    }
}

fn sink(t: &mut Option<Telemetry>) -> Result<&mut Telemetry, ProbeError> {
    t.as_mut().ok_or(ProbeError::Finished)
}

/// Why the run's telemetry cannot be opened or fed; one line naming the option.
#[derive(Debug)]
pub enum ProbeError {
    /// A rate option (`--sample-every`, `--particles-every`) given as 0.
    Zero(&'static str),
    /// The stop signals cannot be handled.
    Signals(crate::interrupt::InstallError),
    /// A sample after the sinks were closed (a bug of the caller).
    Finished,
    /// A live publisher or the recorder failed (its own line).
    Sink(Box<dyn std::error::Error + Send + Sync>),
}

impl ProbeError {
    /// A failure of a sink (the telemetry layer's error, or its message).
    pub fn sink(e: impl Into<Box<dyn std::error::Error + Send + Sync>>) -> ProbeError {
        ProbeError::Sink(e.into())
    }
}

impl fmt::Display for ProbeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ProbeError::Zero(option) => write!(f, "{option} must be at least 1"),
            ProbeError::Signals(e) => e.fmt(f),
            ProbeError::Finished => f.write_str("telemetry already finished"),
            ProbeError::Sink(e) => e.fmt(f),
        }
    }
}

impl std::error::Error for ProbeError {}

impl From<crate::interrupt::InstallError> for ProbeError {
    fn from(e: crate::interrupt::InstallError) -> Self {
        ProbeError::Signals(e)
    }
}

impl From<ProbeError> for crate::error::Error {
    fn from(e: ProbeError) -> Self {
        match e {
            ProbeError::Signals(e) => crate::error::Error::Signals(e),
            e => crate::error::Error::Layer(Box::new(e)),
        }
    }
}

impl crate::driver::Output for Probe {
    fn write(&mut self, f: &crate::driver::Frame<'_, '_>) -> Result<(), crate::error::Error> {
        if self.instruments {
            self.observe_readings(f.world, f.stats, f.samples)?;
        } else {
            self.observe(f.world, f.stats)?;
        }
        Ok(())
    }

    fn finish(&mut self, _: &crate::driver::Frame<'_, '_>) -> Result<(), crate::error::Error> {
        Ok(Probe::finish(self)?)
    }
}
