//! The worker pool a sweep or merge runs on (`--threads`).

use super::options::SweepError;

/// Runs `f` on a pool of `threads` workers (or rayon's default pool).
pub fn with_threads<T: Send>(
    threads: Option<usize>,
    f: impl FnOnce() -> T + Send,
) -> Result<T, SweepError> {
    match threads {
        None => Ok(f()),
        Some(0) => Err(SweepError::Threads("must be >= 1".into())),
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .map(|pool| pool.install(f))
            .map_err(|e| SweepError::Threads(e.to_string())),
    }
}
