//! The host's executor: the kernel's phase chunks on a rayon pool of a fixed size, each
//! phase and each of its chunks timed (the kernel reads no clock; its executor may).

use serde::{Deserialize, Serialize};
use sionne_kernel::{Executor, Phase, MAX_CHUNKS};
use std::sync::Mutex;
use std::time::Instant;

/// The most worker threads a run takes (`--threads`, a sweep's `threads`): far above any
/// machine this runs on, far below what makes starting the pool itself the cost (a
/// thread's stack is reserved per worker; 10 000 workers make a 5-step run take 30 s).
pub const MAX_THREADS: usize = 1024;

/// Why a pool of worker threads cannot be had; the message names `--threads`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ThreadsError {
    /// Zero threads.
    Zero,
    /// More than [`MAX_THREADS`].
    TooMany {
        /// The threads asked for.
        threads: usize,
    },
    /// The system would not start them.
    Start {
        /// The threads asked for.
        threads: usize,
        /// rayon's message.
        why: String,
    },
}

impl std::fmt::Display for ThreadsError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ThreadsError::Zero => f.write_str("--threads must be at least 1"),
            ThreadsError::TooMany { threads } => write!(
                f,
                "--threads {threads}: at most {MAX_THREADS} (this machine has {} cores)",
                std::thread::available_parallelism().map_or(1, std::num::NonZero::get)
            ),
            ThreadsError::Start { threads, why } => {
                write!(f, "cannot start {threads} threads: {why}")
            }
        }
    }
}

impl std::error::Error for ThreadsError {}

/// Runs each phase's chunks on `threads` worker threads.
pub struct Threads {
    /// The workers besides the calling thread (none for one thread).
    pool: Option<rayon::ThreadPool>,
    /// Threads that run a phase's chunks, the calling thread included.
    workers: usize,
    /// Each phase's times since the last [`Threads::take_timing`], and its last call's.
    timing: Mutex<Timing>,
}

/// What [`Threads`] has timed.
#[derive(Default)]
struct Timing {
    /// Each phase's times since the last [`Threads::take_timing`], by [`Phase::index`].
    phases: PhaseTimes,
    /// Each phase's last call: every chunk's busy time, ns, by [`Phase::index`].
    last: [sionne_kernel::heapless::Vec<u64, MAX_CHUNKS>; Phase::ALL.len()],
}

/// The times of one parallel phase over a stretch of steps: its wall time, and the busy
/// time of its chunks, whose spread is the load imbalance (`busy_max_s − busy_mean_s`: the
/// time the average worker waits for the slowest) and whose distance from the wall time
/// is the cost of handing the chunks out and joining them (`wall_s − busy_max_s`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PhaseTime {
    /// Times the phase ran.
    pub calls: u64,
    /// Wall time from handing out the chunks to the last one done, summed over the calls, s.
    pub wall_s: f64,
    /// The least busy chunk's time, summed over the calls, s.
    pub busy_min_s: f64,
    /// The chunks' mean busy time, summed over the calls, s.
    pub busy_mean_s: f64,
    /// The busiest chunk's time, summed over the calls, s.
    pub busy_max_s: f64,
}

impl PhaseTime {
    /// Add one call of wall time `wall_s` whose chunks were busy `busy` s each.
    fn add(&mut self, wall_s: f64, busy: &[f64]) {
        if busy.is_empty() {
            return;
        }
        self.calls += 1;
        self.wall_s += wall_s;
        self.busy_min_s += busy.iter().copied().fold(f64::INFINITY, f64::min);
        self.busy_max_s += busy.iter().copied().fold(0.0, f64::max);
        self.busy_mean_s += busy.iter().sum::<f64>() / busy.len() as f64;
    }
}

/// Every phase's [`PhaseTime`], by [`Phase::index`].
pub type PhaseTimes = [PhaseTime; Phase::ALL.len()];

impl Threads {
    /// A pool of `threads` workers (1: run on the calling thread, no pool).
    ///
    /// # Errors
    ///
    /// No threads, more than [`MAX_THREADS`], or a pool the system would not start.
    pub fn new(threads: usize) -> Result<Threads, ThreadsError> {
        if threads == 0 {
            return Err(ThreadsError::Zero);
        }
        if threads > MAX_THREADS {
            return Err(ThreadsError::TooMany { threads });
        }
        // The calling thread takes a phase's first chunk itself, so the pool holds one
        // worker fewer: the serial code between the phases never shares a core with a
        // worker of this run that is still spinning for work.
        let pool = if threads > 1 {
            Some(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(threads - 1)
                    .thread_name(|k| format!("sionne-{k}"))
                    .build()
                    .map_err(|e| ThreadsError::Start {
                        threads,
                        why: e.to_string(),
                    })?,
            )
        } else {
            None
        };
        Ok(Threads {
            pool,
            workers: threads,
            timing: Mutex::new(Timing::default()),
        })
    }

    /// Number of worker threads.
    pub fn threads(&self) -> usize {
        self.workers
    }

    /// Each phase's times since the last call (or the pool's start), and start again.
    pub fn take_timing(&self) -> PhaseTimes {
        std::mem::take(&mut self.timing().phases)
    }

    fn timing(&self) -> std::sync::MutexGuard<'_, Timing> {
        self.timing
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }
}

impl Executor for Threads {
    fn chunks(&self) -> usize {
        self.workers
    }

    fn run<C: Send>(&self, phase: Phase, chunks: &mut [C], work: &(dyn Fn(&mut C) + Sync)) {
        // The kernel cuts a phase into at most MAX_CHUNKS chunks; any beyond go untimed.
        let mut busy = [0.0f64; MAX_CHUNKS];
        let run_one = |c: &mut C, slot: Option<&mut f64>| match slot {
            Some(b) => {
                let t = Instant::now();
                work(c);
                *b = t.elapsed().as_secs_f64();
            }
            None => work(c),
        };
        let slots = busy
            .iter_mut()
            .map(Some)
            .chain(std::iter::repeat_with(|| None));
        let mut jobs = chunks.iter_mut().zip(slots);
        let start = Instant::now();
        match &self.pool {
            None => jobs.for_each(|(c, b)| run_one(c, b)),
            Some(pool) => pool.in_place_scope(|s| {
                let first = jobs.next();
                for (c, b) in jobs {
                    let run_one = &run_one;
                    s.spawn(move |_| run_one(c, b));
                }
                if let Some((c, b)) = first {
                    run_one(c, b);
                }
            }),
        }
        let wall_s = start.elapsed().as_secs_f64();
        let busy = &busy[..chunks.len().min(MAX_CHUNKS)];
        let mut timing = self.timing();
        timing.phases[phase.index()].add(wall_s, busy);
        let last = &mut timing.last[phase.index()];
        last.clear();
        // Whole nanoseconds: at most MAX_CHUNKS of them, which the Vec holds.
        last.extend(busy.iter().map(|&b| (b * 1e9) as u64));
    }

    fn busy_ns(&self, phase: Phase, out: &mut [u64]) -> bool {
        let timing = self.timing();
        let last = &timing.last[phase.index()];
        if last.len() != out.len() {
            return false;
        }
        out.copy_from_slice(last);
        true
    }
}
