//! The outputs a run writes as it goes, opened together from the run's options: the
//! trace, the telemetry (live publishers, recorder) and the progress bar. A pylon scene
//! adds its force-chain section ([`crate::pylon::force_field::ForceChains`]).

use crate::driver::{Output, RunOptions};
use crate::error::Error;
use crate::probe::{Probe, ProbeOptions};
use crate::progress::Progress;
use crate::telemetry::RunInfo;
use crate::trace::Trace;
use sionne_kernel::Domain;

/// The open outputs of a run.
pub struct Outputs {
    failed: Failed,
    trace: Option<Trace>,
    probe: Option<Probe>,
    progress: Progress,
}

/// An output that could not be opened: the run stops at its start (before the first
/// step), and the others finish, so the summary is still written and names it.
struct Failed(Option<Error>);

impl Output for Failed {
    fn start(&mut self, _: &crate::driver::Frame<'_, '_>) -> Result<(), Error> {
        self.0.take().map_or(Ok(()), Err)
    }

    fn write(&mut self, _: &crate::driver::Frame<'_, '_>) -> Result<(), Error> {
        Ok(())
    }
}

/// What telemetry needs to open: its options, the run's description, the domain and
/// whether the scene has instruments (else the stand-in samples are sent).
pub struct TelemetrySetup<'a> {
    /// Sinks and rates.
    pub options: &'a ProbeOptions,
    /// The recording's description of the run.
    pub info: RunInfo,
    /// The domain (the stand-in's bands).
    pub domain: Domain,
    /// Whether the scenario hands its own instrument readings.
    pub instruments: bool,
}

impl Outputs {
    /// Open the trace (if asked), the telemetry (if asked) and a progress bar over
    /// `steps`; `dt` is the time step, s. An output that cannot be opened stops the run
    /// at its start, naming the option.
    pub fn open(
        opts: &RunOptions,
        steps: u64,
        dt: f64,
        telemetry: Option<TelemetrySetup<'_>>,
    ) -> Outputs {
        let mut failed = None;
        let trace = match &opts.trace {
            Some(p) => crate::output::check_one("--trace", p)
                .and_then(|p| Trace::create(&p, opts.trace_every))
                .map_err(|e| failed = Some(e))
                .ok(),
            None => None,
        };
        let probe = match telemetry {
            Some(t) if failed.is_none() => {
                Probe::open(t.options, &t.info, t.domain, dt, t.instruments)
                    .map_err(|e| failed = Some(Error::from(e)))
                    .ok()
            }
            _ => None,
        };
        Outputs {
            failed: Failed(failed),
            trace,
            probe,
            progress: Progress::new(steps, opts.progress),
        }
    }

    /// The outputs in the order the loop calls them, with `extra` last.
    pub fn list<'a>(
        &'a mut self,
        extra: impl IntoIterator<Item = &'a mut dyn Output>,
    ) -> Vec<&'a mut dyn Output> {
        let mut v: Vec<&'a mut dyn Output> = Vec::with_capacity(6);
        v.push(&mut self.failed);
        if let Some(t) = self.trace.as_mut() {
            v.push(t);
        }
        if let Some(p) = self.probe.as_mut() {
            v.push(p);
        }
        v.push(&mut self.progress);
        v.extend(extra);
        v
    }
}
