//! The host's executor: the kernel's phase chunks on a rayon pool of a fixed size.

use sionne_kernel::Executor;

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
    pool: Option<rayon::ThreadPool>,
    threads: usize,
}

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
        let pool = if threads > 1 {
            Some(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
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
        Ok(Threads { pool, threads })
    }

    /// Number of worker threads.
    pub fn threads(&self) -> usize {
        self.threads
    }
}

impl Executor for Threads {
    fn chunks(&self) -> usize {
        self.threads
    }

    fn run<C: Send>(&self, chunks: &mut [C], work: &(dyn Fn(&mut C) + Sync)) {
        match &self.pool {
            None => chunks.iter_mut().for_each(work),
            Some(pool) => pool.scope(|s| {
                for c in chunks.iter_mut() {
                    s.spawn(move |_| work(c));
                }
            }),
        }
    }
}
