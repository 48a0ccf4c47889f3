//! The host's executor: the kernel's phase chunks on a rayon pool of a fixed size.

use sionne_kernel::Executor;

/// The most worker threads a run takes (`--threads`, a sweep's `threads`): far above any
/// machine this runs on, far below what makes starting the pool itself the cost (a
/// thread's stack is reserved per worker; 10 000 workers make a 5-step run take 30 s).
pub const MAX_THREADS: usize = 1024;

/// Runs each phase's chunks on `threads` worker threads.
pub struct Threads {
    pool: Option<rayon::ThreadPool>,
    threads: usize,
}

impl Threads {
    /// A pool of `threads` workers (1: run on the calling thread, no pool).
    pub fn new(threads: usize) -> Result<Threads, String> {
        if threads == 0 {
            return Err("--threads must be at least 1".into());
        }
        if threads > MAX_THREADS {
            return Err(format!(
                "--threads {threads}: at most {MAX_THREADS} (this machine has {} cores)",
                std::thread::available_parallelism().map_or(1, std::num::NonZero::get)
            ));
        }
        let pool = if threads > 1 {
            Some(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .thread_name(|k| format!("sionne-{k}"))
                    .build()
                    .map_err(|e| format!("cannot start {threads} threads: {e}"))?,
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
