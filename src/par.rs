//! The parallel loops of the engines, compiled once per output type.
//!
//! Each CPU engine runs `(0..n).map(f)` on rayon's pool, and `f` is
//! generic over the model and the number type. Handed to rayon as a
//! closure, it would make rayon's machinery (jobs, bridges, collectors)
//! compile again for every model × number type: about 15 % of the
//! library's LLVM input (issue 29, build time). Here `f` is a trait object,
//! called once per block or candidate, so that machinery compiles once per
//! output type.

use rayon::prelude::*;

/// `(0..n).map(f)` in parallel, in order.
pub(crate) fn par_map<S: Send>(n: usize, f: &(dyn Fn(usize) -> S + Sync)) -> Vec<S> {
    (0..n).into_par_iter().map(f).collect()
}

/// `(0..n).map(|i| f(&mut scratch, i))` in parallel, in order, with one
/// `scratch = init()` per rayon split (as `map_init`).
pub(crate) fn par_map_init<W, S: Send>(
    n: usize,
    init: &(dyn Fn() -> W + Sync),
    f: &(dyn Fn(&mut W, usize) -> S + Sync),
) -> Vec<S> {
    (0..n).into_par_iter().map_init(init, f).collect()
}
