//! Work split over the cores in contiguous runs (std's scoped threads; no thread pool): what
//! the atlas encoding and MikkTSpace share. Small inputs stay on the calling thread.

/// The fewest items worth a thread of their own.
const MIN_RUN: usize = 4096;

/// The cores to split over.
pub(crate) fn threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// `out[i] = f(&items[i])` for every item (`out` as long as `items`), in runs over the cores.
pub(crate) fn fill<T: Sync, U: Send>(items: &[T], out: &mut [U], f: impl Fn(&T) -> U + Sync) {
    debug_assert_eq!(items.len(), out.len());
    let per = items.len().div_ceil(threads()).max(MIN_RUN);
    if items.len() <= per {
        for (x, o) in items.iter().zip(out) {
            *o = f(x);
        }
        return;
    }
    std::thread::scope(|scope| {
        for (src, dst) in items.chunks(per).zip(out.chunks_mut(per)) {
            let f = &f;
            scope.spawn(move || {
                for (x, o) in src.iter().zip(dst) {
                    *o = f(x);
                }
            });
        }
    });
}

/// `f` of every item, in order, in runs over the cores.
pub(crate) fn map<T: Sync, U: Send + Copy + Default>(
    items: &[T],
    f: impl Fn(&T) -> U + Sync,
) -> Vec<U> {
    let mut out = vec![U::default(); items.len()];
    fill(items, &mut out, f);
    out
}

/// `f` of each run of `items` (one per core, or the whole where it is small), in order.
pub(crate) fn runs<T: Sync, U: Send>(items: &[T], f: impl Fn(&[T]) -> U + Sync) -> Vec<U> {
    let threads = threads();
    if items.len() < MIN_RUN || threads < 2 {
        return vec![f(items)];
    }
    let per = items.len().div_ceil(threads);
    std::thread::scope(|scope| {
        let runs: Vec<_> = items
            .chunks(per)
            .map(|c| {
                let f = &f;
                scope.spawn(move || f(c))
            })
            .collect();
        runs.into_iter()
            .map(|r| r.join().expect("a worker thread panicked"))
            .collect()
    })
}
