//! The fixed chunks the harness's passes work on: named views of the buffers one pass
//! writes, cut into pieces of [`CHUNK`] agents (or followers) whatever the
//! thread count, and run one after another or on rayon's threads. Both visit the same
//! pieces in the same order, so the results are the same.

use std::vec::Vec;

use rayon::prelude::*;

/// Agents per parallel task.
pub const CHUNK: usize = 1024;
/// Below this many agents a run is sequential (threads would cost more than they save).
pub const PARALLEL_MIN: usize = 2 * CHUNK;

/// Buffers of a range of agents that can be cut into consecutive pieces.
pub(crate) trait Cut: Sized + Send {
    /// Agents (or followers) left.
    fn len(&self) -> usize;

    /// Cuts the first `n` (all when fewer are left) off `self`.
    fn split_off(&mut self, n: usize) -> Self;

    /// The pieces of `len` (the last one shorter), in order: the same cuts as
    /// `chunks_mut` of each buffer.
    fn chunks(self, len: usize) -> impl Iterator<Item = Self> {
        let mut rest = self;
        core::iter::from_fn(move || (rest.len() > 0).then(|| rest.split_off(len)))
    }
}

/// Cuts the first `len` values off the slice `s`.
pub(crate) fn cut<'a, T>(s: &mut &'a mut [T], len: usize) -> &'a mut [T] {
    let (head, tail) = core::mem::take(s).split_at_mut(len);
    *s = tail;
    head
}

/// Runs `job(index, piece)` on every piece of `len` of `whole`: on rayon's threads when
/// `parallel`, else in order.
pub(crate) fn for_each<C: Cut>(
    parallel: bool,
    whole: C,
    len: usize,
    job: impl Fn(usize, C) + Sync + Send,
) {
    if parallel {
        let pieces: Vec<C> = whole.chunks(len).collect();
        pieces
            .into_par_iter()
            .enumerate()
            .for_each(|(ci, c)| job(ci, c));
    } else {
        whole.chunks(len).enumerate().for_each(|(ci, c)| job(ci, c));
    }
}

/// [`for_each`] for a `job` that may find something (a non-finite state, say): the
/// finding of the lowest `key`, whichever piece and thread found it.
pub(crate) fn find_min<C: Cut, T: Send, K: Ord + Send>(
    parallel: bool,
    whole: C,
    len: usize,
    job: impl Fn(usize, C) -> Option<T> + Sync + Send,
    key: impl Fn(&T) -> K + Sync + Send,
) -> Option<T> {
    if parallel {
        let pieces: Vec<C> = whole.chunks(len).collect();
        pieces
            .into_par_iter()
            .enumerate()
            .filter_map(|(ci, c)| job(ci, c))
            .min_by_key(key)
    } else {
        whole
            .chunks(len)
            .enumerate()
            .filter_map(|(ci, c)| job(ci, c))
            .min_by_key(key)
    }
}

/// The rates at a grid time of a range of agents (`m` values each): nominal drift,
/// disturbance, true rate under the held control.
pub(crate) struct Rates<'a> {
    pub m: usize,
    pub f: &'a mut [f64],
    pub dtick: &'a mut [f64],
    pub xdot: &'a mut [f64],
}

impl Cut for Rates<'_> {
    fn len(&self) -> usize {
        self.f.len() / self.m
    }

    fn split_off(&mut self, n: usize) -> Self {
        let q = n.min(self.len()) * self.m;
        Rates {
            m: self.m,
            f: cut(&mut self.f, q),
            dtick: cut(&mut self.dtick, q),
            xdot: cut(&mut self.xdot, q),
        }
    }
}

/// What one RK4 step updates for a range of agents: the states and the rates at the
/// step's end.
pub(crate) struct Stepped<'a> {
    pub x: &'a mut [f64],
    pub rates: Rates<'a>,
}

impl Cut for Stepped<'_> {
    fn len(&self) -> usize {
        self.rates.len()
    }

    fn split_off(&mut self, n: usize) -> Self {
        let rates = self.rates.split_off(n);
        Stepped {
            x: cut(&mut self.x, rates.f.len()),
            rates,
        }
    }
}
