//! The worker threads of a run, a sweep, or the event times of a run's result: the one
//! place a thread pool is made.

/// The most worker threads a run or a sweep starts: a larger `threads` is capped to it
/// here (the Python binding refuses it with a `ConfigError` instead). Far above any
/// useful count, low enough that creating the pool is quick and cannot exhaust the
/// system's threads.
pub const MAX_THREADS: usize = 1024;

/// Runs `parallel` on `threads` worker threads (`None`: rayon's global pool; more than
/// [`MAX_THREADS`]: that many), or `sequential` for `Some(1)` or when the pool cannot be
/// made. The one place a run ([`run_with`](super::run_with)), a sweep or a result's
/// event times ([`EventColumns::times`](super::EventColumns::times)) make a thread pool.
pub(crate) fn on_threads<T: Send>(
    threads: Option<usize>,
    parallel: impl FnOnce() -> T + Send,
    sequential: impl FnOnce() -> T,
) -> T {
    match threads {
        Some(1) => sequential(),
        Some(t) => match rayon::ThreadPoolBuilder::new()
            .num_threads(t.min(MAX_THREADS))
            .build()
        {
            Ok(pool) => pool.install(parallel),
            Err(_) => sequential(),
        },
        None => parallel(),
    }
}
