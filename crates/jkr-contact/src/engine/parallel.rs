//! Threading helpers of the engine's passes, no physics: the parallel-or-serial thresholds,
//! contiguous pieces (`par_pieces`: two-ended on two threads, rayon's halving otherwise),
//! the awake wait at a pass's end, and the deterministic fixed-chunk sum.

use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};

use super::Engine;

/// Systems smaller than this run their loops serially (rayon dispatch costs microseconds).
/// Serial and parallel paths give bit-identical results.
pub(crate) const PAR_MIN_ITEMS: usize = 2048;
/// Minimum items per rayon task.
pub(crate) const PAR_MIN_LEN: usize = 512;
/// Fixed chunk of the deterministic sums.
pub(crate) const SUM_CHUNK: usize = 2048;

impl Engine {
    pub(crate) fn parallel_particles(&self) -> bool {
        self.particles.pos.len() >= PAR_MIN_ITEMS
    }

    pub(crate) fn parallel_pairs(&self) -> bool {
        self.list.pairs.len() >= PAR_MIN_ITEMS
    }
}

/// Data of a parallel loop that can be cut at an item index: slices and tuples of slices of
/// the same length.
pub(crate) trait Split: Sized + Send {
    fn split_at(self, mid: usize) -> (Self, Self);
}

impl<T: Send> Split for &mut [T] {
    #[inline]
    fn split_at(self, mid: usize) -> (Self, Self) {
        self.split_at_mut(mid)
    }
}

impl<T: Sync> Split for &[T] {
    #[inline]
    fn split_at(self, mid: usize) -> (Self, Self) {
        <[T]>::split_at(self, mid)
    }
}

impl<A: Split, B: Split> Split for (A, B) {
    #[inline]
    fn split_at(self, mid: usize) -> (Self, Self) {
        let (a0, a1) = self.0.split_at(mid);
        let (b0, b1) = self.1.split_at(mid);
        ((a0, b0), (a1, b1))
    }
}

/// How long the first half of a split waits for its stolen second half by spinning before
/// it blocks in rayon (a stalled or descheduled thief on a busy machine).
const SPIN_LIMIT: std::time::Duration = std::time::Duration::from_micros(500);

/// Waits until `done` spinning (with `help`, running pending rayon jobs meanwhile: the
/// stolen pieces of a halving) and yielding to the OS now and then, for at most
/// [`SPIN_LIMIT`]; then returns, and the caller's join blocks as usual.
fn wait_awake(done: &AtomicBool, help: bool) {
    let t0 = std::time::Instant::now();
    let mut idle = 0u32;
    while !done.load(Ordering::Acquire) {
        if help {
            if let Some(rayon::Yield::Executed) = rayon::yield_now() {
                continue;
            }
        }
        idle += 1;
        if idle % 64 == 0 {
            if t0.elapsed() > SPIN_LIMIT {
                break;
            }
            std::thread::yield_now();
        } else {
            std::hint::spin_loop();
        }
    }
}

/// Parallel loop over `data` (`len` items) in contiguous pieces: `leaf(offset, piece)` runs
/// on each piece (`offset` = index of its first item) and the results are combined with
/// `reduce` (which must not depend on how the items were cut: e.g. `max`, or `()`). On two
/// threads the pass is self-scheduled from both ends ([`two_ended`]); on other thread counts
/// it is rayon's adaptive halving into multiples of `chunk` items ([`pieces_rec`]).
pub(crate) fn par_pieces<S, R>(
    data: S,
    len: usize,
    chunk: usize,
    leaf: &(impl Fn(usize, S) -> R + Sync),
    reduce: &(impl Fn(R, R) -> R + Sync),
) -> R
where
    S: Split,
    R: Send,
{
    let threads = rayon::current_num_threads();
    if threads == 2 {
        return two_ended(data, len, chunk, leaf, reduce);
    }
    pieces_rec(
        data,
        0,
        len.div_ceil(chunk),
        chunk,
        threads,
        false,
        threads,
        leaf,
        reduce,
    )
}

/// What is left of a two-ended pass: its first item's index, its length and its data.
struct Ends<S> {
    rest: std::sync::Mutex<Option<(usize, usize, S)>>,
    /// Pieces are multiples of this many items.
    quantum: usize,
}

impl<S: Split> Ends<S> {
    /// The size of the next piece when `left` items are left: an eighth of them (guided
    /// self-scheduling), between 1 and 16 quanta.
    #[inline]
    fn piece_len(&self, left: usize) -> usize {
        (left / 8 / self.quantum).clamp(1, 16) * self.quantum
    }

    /// The next piece from the front (`back` false) or the back, with its offset; `None`
    /// when the pass is done.
    #[inline]
    fn take(&self, back: bool) -> Option<(usize, S)> {
        let mut rest = self.rest.lock().unwrap_or_else(|e| e.into_inner());
        let (off, len, data) = rest.take()?;
        let k = self.piece_len(len);
        if len <= k {
            return Some((off, data));
        }
        if back {
            let (a, b) = data.split_at(len - k);
            *rest = Some((off, len - k, a));
            Some((off + len - k, b))
        } else {
            let (a, b) = data.split_at(k);
            *rest = Some((off + k, len - k, b));
            Some((off, a))
        }
    }
}

/// [`par_pieces`] on two threads: the calling thread takes pieces from the front of the
/// pass and the other from the back until they meet. Each thread keeps one contiguous range,
/// so pass after pass the same monomers and pairs stay in its core's cache, as with halves
/// (alternating pieces from one end lose that cache); the meeting point follows the
/// threads' speed, and the pieces shrink as the pass runs out (an eighth of what is left, a
/// quarter to four times `chunk`), so a pass costs a few dozen uncontended locks and ends
/// with at most a small piece of waiting: ~3 % faster than halving into one-chunk pieces
/// (docs/performance.md).
fn two_ended<S, R>(
    data: S,
    len: usize,
    chunk: usize,
    leaf: &(impl Fn(usize, S) -> R + Sync),
    reduce: &(impl Fn(R, R) -> R + Sync),
) -> R
where
    S: Split,
    R: Send,
{
    if len == 0 {
        return leaf(0, data);
    }
    let ends = Ends {
        rest: std::sync::Mutex::new(Some((0, len, data))),
        quantum: (chunk / 4).max(1),
    };
    let work = |back: bool| {
        let mut acc: Option<R> = None;
        while let Some((off, piece)) = ends.take(back) {
            let r = leaf(off, piece);
            acc = Some(match acc {
                None => r,
                Some(a) => reduce(a, r),
            });
        }
        acc
    };
    let started = AtomicBool::new(false);
    let done = AtomicBool::new(false);
    let (a, b) = rayon::join(
        || {
            let r = work(false);
            // The other thread is on its last piece: wait for it awake, not asleep inside
            // join (no pieces of this pass are pending). Not started: join runs it here and
            // it finds nothing left.
            if started.load(Ordering::Acquire) {
                wait_awake(&done, false);
            }
            r
        },
        || {
            started.store(true, Ordering::Release);
            let r = work(true);
            done.store(true, Ordering::Release);
            r
        },
    );
    match (a, b) {
        (Some(a), Some(b)) => reduce(a, b),
        (Some(r), None) | (None, Some(r)) => r,
        (None, None) => unreachable!("a pass of {len} > 0 items has a first piece"),
    }
}

/// Rayon's adaptive halving over fixed chunks (about one piece per thread, split further
/// where work is stolen); the thread that finished its half waits for a stolen other half
/// by spinning (running other pending pieces through `rayon::yield_now`) instead of going to
/// sleep: waking a sleeping thread costs 40-100 us on the development VM, at every end of a
/// parallel pass.
#[allow(clippy::too_many_arguments)]
fn pieces_rec<S, R>(
    data: S,
    offset: usize,
    chunks: usize,
    chunk: usize,
    mut splits: usize,
    migrated: bool,
    threads: usize,
    leaf: &(impl Fn(usize, S) -> R + Sync),
    reduce: &(impl Fn(R, R) -> R + Sync),
) -> R
where
    S: Split,
    R: Send,
{
    let split = chunks > 1
        && if migrated {
            splits = threads.max(splits / 2);
            true
        } else if splits > 0 {
            splits /= 2;
            true
        } else {
            false
        };
    if !split {
        return leaf(offset, data);
    }
    let mid = chunks / 2;
    let (a, b) = data.split_at(mid * chunk);
    let started = AtomicBool::new(false);
    let done = AtomicBool::new(false);
    let (ra, rb) = rayon::join_context(
        |ctx| {
            let r = pieces_rec(
                a,
                offset,
                mid,
                chunk,
                splits,
                ctx.migrated(),
                threads,
                leaf,
                reduce,
            );
            // The other half was stolen and runs: wait for it awake (helping with pending
            // pieces) rather than asleep inside join. Not started: join runs it here.
            if started.load(Ordering::Acquire) {
                wait_awake(&done, true);
            }
            r
        },
        |ctx| {
            started.store(true, Ordering::Release);
            let r = pieces_rec(
                b,
                offset + mid * chunk,
                chunks - mid,
                chunk,
                splits,
                ctx.migrated(),
                threads,
                leaf,
                reduce,
            );
            done.store(true, Ordering::Release);
            r
        },
    );
    reduce(ra, rb)
}

/// Deterministic sum: fixed chunks summed in order, whatever the thread count.
pub(crate) fn det_sum<T: Sync>(
    items: &[T],
    sums: &mut Vec<f64>,
    parallel: bool,
    f: impl Fn(&T) -> f64 + Sync,
) -> f64 {
    let chunks = items.len().div_ceil(SUM_CHUNK);
    if sums.len() < chunks {
        sums.resize(chunks, 0.0);
    }
    let sums = &mut sums[..chunks];
    let chunk_sum = |(s, c): (&mut f64, &[T])| *s = c.iter().map(&f).sum::<f64>();
    if parallel {
        sums.par_iter_mut()
            .zip(items.par_chunks(SUM_CHUNK))
            .for_each(chunk_sum);
    } else {
        sums.iter_mut()
            .zip(items.chunks(SUM_CHUNK))
            .for_each(chunk_sum);
    }
    sums.iter().sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `par_pieces` hands every item to exactly one leaf, with its offset, on 1 to 16
    /// threads (the two-ended scheme and the halving), for lengths around the piece sizes.
    #[test]
    fn par_pieces_covers_each_item_once() {
        for threads in [1, 2, 3, 4, 8, 16] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            for chunk in [1, 4, 256] {
                for len in [0, 1, 3, 63, 64, 65, 1000, 4097, 25_000] {
                    let mut v = vec![u32::MAX; len];
                    let count = pool.install(|| {
                        par_pieces(
                            &mut v[..],
                            len,
                            chunk,
                            &|off, piece: &mut [u32]| {
                                for (i, x) in piece.iter_mut().enumerate() {
                                    assert_eq!(*x, u32::MAX, "item {} twice", off + i);
                                    *x = (off + i) as u32;
                                }
                                piece.len()
                            },
                            &|a, b| a + b,
                        )
                    });
                    assert_eq!(count, len, "threads {threads} chunk {chunk} len {len}");
                    assert!(v.iter().enumerate().all(|(i, &x)| x == i as u32));
                }
            }
        }
    }
}
