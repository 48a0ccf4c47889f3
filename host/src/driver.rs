//! The one run loop: prime the world, then step it, and after the priming and after
//! every step let the scenario read its instruments and hand each output the frame; stop
//! at the end, at a kernel stop, at a signal or at an output's failure; then finish every
//! output (each one even when another failed).
//!
//! The pylon scene's settling and its flow, and a plain scene's run, all go through
//! [`drive`]: it is the only caller of the kernel's `step`.
//!
//! ```text
//! prime → observe → outputs.start
//! for each step: step → observe → outputs.write → signal?
//! outputs.finish (all of them) → Outcome
//! ```

use crate::arena::{Refused, Stage};
use crate::error::Error;
use crate::telemetry::FaceLoadSample;
use crate::threads::{PhaseTimes, Threads};
use serde::{Deserialize, Serialize};
use sionne_kernel::{Params, PressureSample, StepStats, VelocitySample, World};
use std::time::Instant;

/// What stopped a run before its end.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Stop {
    /// The kernel refused a step (unstable, a capacity exceeded): the scene's doing.
    Kernel,
    /// A signal (Ctrl-C, SIGTERM, SIGHUP): the run may simply be run again.
    Signal,
    /// An output could not be written (a full disk, a closed pipe): the run may be run
    /// again once the output is fixed.
    Output,
}

/// How long to run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Length {
    /// A number of steps.
    Steps(u64),
    /// A simulated duration, s.
    Duration(f64),
}

/// Options of `sionne run`: the length and the outputs written as the run goes.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// Steps or duration (None: the scene's `run.steps`/`run.duration`).
    pub length: Option<Length>,
    /// Worker threads.
    pub threads: usize,
    /// CSV trace file.
    pub trace: Option<std::path::PathBuf>,
    /// Trace every K steps.
    pub trace_every: u64,
    /// Show a progress bar (only on a terminal).
    pub progress: bool,
    /// Write the force-chain section in front of the pylon here at the end (pylon
    /// scenes only).
    pub force_chains: Option<std::path::PathBuf>,
    /// Write the plan-view velocity field at mid-height here at the end (pylon scenes).
    pub plan_view: Option<std::path::PathBuf>,
    /// Write the plan-view force chains at mid-height here at the end (pylon scenes).
    pub plan_chains: Option<std::path::PathBuf>,
}

/// One sampling instant's instrument readings, as the telemetry takes them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Samples {
    /// The pressure cells.
    pub pressure: PressureSample,
    /// The velocity probes.
    pub velocity: VelocitySample,
    /// The load on the pylon's upstream face, whole and per height band.
    pub face_load: FaceLoadSample,
}

/// What the outputs see after the priming and after each step.
pub struct Frame<'a, 'w> {
    /// The world after the step.
    pub world: &'a World<'w>,
    /// The step parameters.
    pub params: &'a Params,
    /// The step's statistics.
    pub stats: &'a StepStats,
    /// The time step, s (times are `step · dt` in double precision).
    pub dt: f64,
    /// The scenario's instrument readings, when it sampled them at this step.
    pub samples: Option<&'a Samples>,
}

/// Something written as the run goes: the trace, telemetry, progress, force chains.
pub trait Output {
    /// After the priming evaluation (step 0).
    ///
    /// # Errors
    ///
    /// The output's failure (the run stops, the other outputs finish).
    fn start(&mut self, frame: &Frame<'_, '_>) -> Result<(), Error> {
        self.write(frame)
    }

    /// After every step.
    ///
    /// # Errors
    ///
    /// The output's failure (the run stops, the other outputs finish).
    fn write(&mut self, frame: &Frame<'_, '_>) -> Result<(), Error>;

    /// Once at the end, with the last state (also after a stop).
    ///
    /// # Errors
    ///
    /// The output's failure (the other outputs still finish).
    fn finish(&mut self, _frame: &Frame<'_, '_>) -> Result<(), Error> {
        Ok(())
    }
}

/// A scene's part in the loop: its instruments and what a kernel stop means for it.
pub trait Scenario {
    /// Read the instruments after the priming (step 0) and after each step; the samples
    /// when they were read at this step.
    ///
    /// # Errors
    ///
    /// A failure reading them (it stops the run).
    fn observe(
        &mut self,
        _world: &World<'_>,
        _params: &Params,
        _step: u64,
    ) -> Result<Option<Samples>, Error> {
        Ok(None)
    }

    /// One line saying what the kernel's stop at `time_s` (s) means and what would fix it.
    fn explain(
        &self,
        err: &sionne_kernel::Error,
        world: &World<'_>,
        params: &Params,
        time_s: f64,
    ) -> String;

    /// The phase, for messages (`settling`, `flow`, `run`).
    fn phase(&self) -> &'static str;
}

/// How a drive ended.
#[derive(Clone, Debug, Default)]
pub struct Outcome {
    /// The last step's statistics.
    pub stats: StepStats,
    /// Neighbour-list builds (the priming's included).
    pub rebuilds: u64,
    /// Wall-clock time of the stepping, s.
    pub wall_s: f64,
    /// Largest overlap ratio of any step.
    pub max_overlap: f64,
    /// Why it stopped early (one line), and what stopped it.
    pub stopped: Option<(Stop, String)>,
    /// Times the storage grew (a list build found a table too small).
    pub growths: u32,
    /// Each parallel phase's times over the stepping (the priming excluded).
    pub phases: PhaseTimes,
}

impl Outcome {
    /// The error line, if it stopped early.
    #[must_use]
    pub fn error(&self) -> Option<String> {
        self.stopped.as_ref().map(|(_, e)| e.clone())
    }
}

/// Drive the world of `stage` for `steps` steps of `params` on `threads` (see the module
/// doc); `dt` is the scene's time step in double precision, s; `origin` names the scene
/// in messages. A list build that finds a table too small grows the stage's storage and
/// takes the step again (same bits as with that storage from the start).
pub fn drive(
    stage: &mut Stage<'_>,
    params: &Params,
    dt: f64,
    threads: &Threads,
    steps: u64,
    scenario: &mut dyn Scenario,
    outputs: &mut [&mut dyn Output],
    origin: &str,
) -> Outcome {
    let mut out = Outcome {
        rebuilds: 1,
        ..Outcome::default()
    };
    let stop = |out: &mut Outcome, why: Stop, line: String| {
        if out.stopped.is_none() {
            out.stopped = Some((why, line));
        }
    };
    let mut world = match stage.world() {
        Ok(w) => w,
        Err(e) => return stopped(out, format!("{origin}: {e}")),
    };
    let primed = loop {
        match world.prime(params, threads) {
            Ok(s) => break Ok(s),
            Err(e) => {
                let parked = world.park_to_grow();
                match stage.after_refusal(parked, &e) {
                    Ok(Refused::Grown(w)) => world = w,
                    Ok(Refused::Stopped(w, line)) => {
                        world = w;
                        break Err(
                            line.unwrap_or_else(|| scenario.explain(&e, &world, params, 0.0))
                        );
                    }
                    Err(e) => return stopped(out, format!("{origin}: {e}")),
                }
            }
        }
    };
    match primed {
        Ok(s) => {
            out.stats = s;
            out.max_overlap = f64::from(s.max_overlap_ratio);
        }
        Err(line) => stop(&mut out, Stop::Kernel, line),
    }
    // The outputs start even when the priming failed: the trace keeps its step-0 row.
    if let Err(e) = after(&world, params, dt, &out.stats, scenario, outputs, true) {
        stop(&mut out, Stop::Output, e.to_string());
    }
    let mut ok = out.stopped.is_none();
    threads.take_timing();
    let start = Instant::now();
    let mut k = 0;
    let mut cross_refused = false;
    while ok && k < steps {
        match world.step(params, threads) {
            Ok(s) => {
                k += 1;
                out.stats = s;
                out.rebuilds += u64::from(s.rebuilt);
                out.max_overlap = out.max_overlap.max(f64::from(s.max_overlap_ratio));
                // Room for the outputs of the pairs that cross between the threads' ranges
                // (without it the next steps run on fewer ranges: the same bits, slower).
                let wanted = world.cross_pairs_wanted();
                if wanted > world.capacity().cross_pairs && !cross_refused {
                    let parked = world.park_to_grow();
                    (world, cross_refused) = match stage.with_cross_pairs(parked, wanted) {
                        Ok(resumed) => resumed,
                        Err(e) => return stopped(out, format!("{origin}: {e}")),
                    };
                }
            }
            Err(e) => {
                // A table too small leaves the world as before the step: grow, step again.
                let parked = world.park_to_grow();
                match stage.after_refusal(parked, &e) {
                    Ok(Refused::Grown(w)) => {
                        world = w;
                        continue;
                    }
                    Ok(Refused::Stopped(w, line)) => {
                        world = w;
                        let t = world.step_count() as f64 * dt;
                        let line = line.unwrap_or_else(|| scenario.explain(&e, &world, params, t));
                        stop(&mut out, Stop::Kernel, line);
                    }
                    Err(e) => return stopped(out, format!("{origin}: {e}")),
                }
                break;
            }
        }
        if let Err(e) = after(&world, params, dt, &out.stats, scenario, outputs, false) {
            stop(&mut out, Stop::Output, e.to_string());
            break;
        }
        if let Some(signal) = crate::interrupt::received() {
            let line = format!(
                "{origin}: interrupted ({signal}) during the {} at step {}",
                scenario.phase(),
                world.step_count()
            );
            stop(&mut out, Stop::Signal, line);
            break;
        }
        ok = out.stopped.is_none();
    }
    out.wall_s = start.elapsed().as_secs_f64();
    out.phases = threads.take_timing();
    let frame = Frame {
        world: &world,
        params,
        stats: &out.stats,
        dt,
        samples: None,
    };
    let mut failed = None;
    for o in outputs.iter_mut() {
        if let Err(e) = o.finish(&frame) {
            failed.get_or_insert(e);
        }
    }
    if let Some(e) = failed {
        stop(&mut out, Stop::Output, e.to_string());
    }
    let parked = world.park();
    stage.park(parked);
    out.growths = stage.growths();
    out
}

/// `out` stopped by the kernel with `line` (the world could not be resumed: nothing of it
/// is left to finish the outputs with).
fn stopped(mut out: Outcome, line: String) -> Outcome {
    out.stopped.get_or_insert((Stop::Kernel, line));
    out
}

/// The scenario's readings, then every output, after the priming (`first`) or a step.
fn after(
    world: &World<'_>,
    params: &Params,
    dt: f64,
    stats: &StepStats,
    scenario: &mut dyn Scenario,
    outputs: &mut [&mut dyn Output],
    first: bool,
) -> Result<(), Error> {
    let samples = scenario.observe(world, params, world.step_count())?;
    let frame = Frame {
        world,
        params,
        stats,
        dt,
        samples: samples.as_ref(),
    };
    for o in outputs.iter_mut() {
        if first {
            o.start(&frame)?;
        } else {
            o.write(&frame)?;
        }
    }
    Ok(())
}
