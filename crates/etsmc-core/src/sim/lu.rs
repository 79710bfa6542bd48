//! The LU factorization of `H` the centralized laws solve with, stoppable between
//! columns.
//!
//! At `N = DENSE_LIMIT` followers the factorization takes seconds, before the first
//! step; [`StoppableLu::new`] polls the stop flag after every column so that Ctrl-C is
//! not held for its duration. The arithmetic is nalgebra's [`nalgebra::LU`] step for
//! step (the same elimination calls in the same order), so the factors are identical to
//! it, bit for bit; the solve ([`StoppableLu::solve_mut`]) runs nalgebra's substitutions
//! on the factors' columns as plain slices, the same operations on every value in the
//! same order, so its solutions are identical too (and a solve of a few followers costs
//! a fraction of the general matrix views' set-up).

use core::sync::atomic::{AtomicBool, Ordering};

use std::vec::Vec;

use nalgebra::DMatrix;
use nalgebra::linalg::{gauss_step, gauss_step_swap};

use super::scenario::{Law, Scenario};

/// `stop` was set while `H` was factorized.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Stopped;

/// LU with partial (row) pivoting of a square matrix.
#[derive(Debug, Clone)]
pub(crate) struct StoppableLu {
    /// `L` below the diagonal (unit diagonal, not stored) and `U` on and above it, column
    /// by column: entry `(r, c)` at `c n + r`.
    lu: DMatrix<f64>,
    /// The row swaps of the pivoting, in the order they were made (nalgebra's
    /// `PermutationSequence`).
    swaps: Vec<(usize, usize)>,
}

impl StoppableLu {
    /// The factorization of `H` that `sc`'s law solves with: none for the local law,
    /// which solves nothing.
    pub(crate) fn of_law(sc: &Scenario, stop: &AtomicBool) -> Result<Option<StoppableLu>, Stopped> {
        match sc.law {
            Law::Local => Ok(None),
            _ => StoppableLu::new(sc.graph.h_matrix(), stop)
                .map(Some)
                .ok_or(Stopped),
        }
    }

    /// Factorizes `matrix` (square); `None` as soon as `stop` is seen set.
    pub(crate) fn new(mut matrix: DMatrix<f64>, stop: &AtomicBool) -> Option<StoppableLu> {
        let n = matrix.nrows().min(matrix.ncols());
        let mut swaps = Vec::new();
        for i in 0..n {
            if stop.load(Ordering::Relaxed) {
                return None;
            }
            // As nalgebra's `LU::new`.
            let piv = matrix.view_range(i.., i).icamax() + i;
            let diag = matrix[(piv, i)];
            if diag == 0.0 {
                continue;
            }
            if piv != i {
                swaps.push((i, piv));
                matrix.columns_range_mut(..i).swap_rows(i, piv);
                gauss_step_swap(&mut matrix, diag, i, piv);
            } else {
                gauss_step(&mut matrix, diag, i);
            }
        }
        Some(StoppableLu { lu: matrix, swaps })
    }

    /// Solves `H y = b` in place (`b`: N values), as nalgebra's `LU::solve_mut`: the row
    /// swaps, then `L`'s forward substitution by columns (`b[r] -= b[c] L[r, c]` for the
    /// rows below `c`; nalgebra's `axpy` computes `-b[c] L[r, c] 1 + 1 b[r]`, the same
    /// value), then `U`'s backward one (`b[c] /= U[c, c]`, then `b[r] -= b[c] U[r, c]`
    /// above it); `false` (and `b` garbage) when `H` is singular. Compiled for each N up
    /// to [`UNROLLED`] (the loops unrolled: a sweep's runs and the paper's example have
    /// a few followers) and for any N.
    #[inline]
    pub(crate) fn solve_mut(&self, b: &mut [f64]) -> bool {
        match b.len() {
            1 => self.solve_n::<1>(b),
            2 => self.solve_n::<2>(b),
            3 => self.solve_n::<3>(b),
            4 => self.solve_n::<4>(b),
            5 => self.solve_n::<5>(b),
            6 => self.solve_n::<6>(b),
            7 => self.solve_n::<7>(b),
            UNROLLED => self.solve_n::<UNROLLED>(b),
            _ => self.solve_n::<ANY_N>(b),
        }
    }

    /// [`StoppableLu::solve_mut`] for `N` values (`ANY_N`: `b.len()`).
    #[inline(always)]
    fn solve_n<const N: usize>(&self, b: &mut [f64]) -> bool {
        let n = if N == ANY_N { b.len() } else { N };
        let (b, lu) = (&mut b[..n], &self.lu.as_slice()[..n * n]);
        for &(i, piv) in &self.swaps {
            b.swap(i, piv);
        }
        for (c, col) in lu.chunks_exact(n).enumerate() {
            let (head, below) = b.split_at_mut(c + 1);
            let v = head[c];
            for (y, &l) in below.iter_mut().zip(&col[c + 1..]) {
                *y -= v * l;
            }
        }
        for (c, col) in lu.chunks_exact(n).enumerate().rev() {
            let d = col[c];
            if d == 0.0 {
                return false;
            }
            let (above, rest) = b.split_at_mut(c);
            let v = rest[0] / d;
            rest[0] = v;
            for (y, &u) in above.iter_mut().zip(col) {
                *y -= v * u;
            }
        }
        true
    }
}

/// The largest N whose solve has its own copy, the loops unrolled.
const UNROLLED: usize = 8;

/// The `N` of [`StoppableLu::solve_n`] for any number of values.
const ANY_N: usize = 0;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equals_nalgebra_lu_bit_for_bit() {
        // A nonsymmetric matrix that needs pivoting.
        let n = 37;
        let h = DMatrix::from_fn(n, n, |i, j| {
            let x = ((i * 31 + j * 17) % 23) as f64 - 11.0;
            if i == j { x + 0.5 } else { x / 7.0 }
        });
        let ours = StoppableLu::new(h.clone(), &AtomicBool::new(false)).unwrap();
        let theirs = h.lu();
        let mut a: Vec<f64> = (0..n).map(|i| (i as f64).sin()).collect();
        let mut b = nalgebra::DVector::from_column_slice(&a);
        assert!(ours.solve_mut(&mut a));
        assert!(theirs.solve_mut(&mut b));
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&a), bits(b.as_slice()));
        assert_eq!(ours.lu, *theirs.lu_internal());
    }

    #[test]
    fn every_unrolled_size_equals_nalgebra_bit_for_bit() {
        for n in 1..=UNROLLED + 1 {
            let h = DMatrix::from_fn(n, n, |i, j| {
                let x = ((i * 13 + j * 7) % 11) as f64 - 5.0;
                if i == j { x + 0.25 } else { x / 3.0 }
            });
            let ours = StoppableLu::new(h.clone(), &AtomicBool::new(false)).unwrap();
            let mut a: Vec<f64> = (0..n).map(|i| (i as f64 + 0.5).cos()).collect();
            let mut b = nalgebra::DVector::from_column_slice(&a);
            assert_eq!(
                ours.solve_mut(&mut a),
                h.clone().lu().solve_mut(&mut b),
                "n = {n}"
            );
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&a), bits(b.as_slice()), "n = {n}");
        }
    }

    #[test]
    fn a_zero_pivot_is_singular() {
        // Rank 1: the second column's pivot is exactly 0 after the first elimination.
        let h = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 4.0]);
        let lu = StoppableLu::new(h.clone(), &AtomicBool::new(false)).unwrap();
        let mut b = [1.0, 1.0];
        assert!(!lu.solve_mut(&mut b));
        assert!(
            !h.lu()
                .solve_mut(&mut nalgebra::DVector::from_column_slice(&[1.0, 1.0]))
        );
    }

    #[test]
    fn a_set_stop_flag_ends_it() {
        let h = DMatrix::<f64>::identity(5, 5);
        assert!(StoppableLu::new(h, &AtomicBool::new(true)).is_none());
    }
}
