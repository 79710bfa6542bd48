//! The LU factorization of `H` the centralized laws solve with, stoppable between
//! columns.
//!
//! At `N = DENSE_LIMIT` followers the factorization takes seconds, before the first
//! step; [`StoppableLu::new`] polls the stop flag after every column so that Ctrl-C is
//! not held for its duration. The arithmetic is nalgebra's [`nalgebra::LU`] step for
//! step (the same elimination calls in the same order, the same solve), so the factors
//! and every solution are identical to it, bit for bit.

use core::sync::atomic::{AtomicBool, Ordering};

use nalgebra::linalg::{PermutationSequence, gauss_step, gauss_step_swap};
use nalgebra::{DMatrix, DVector, Dyn};

use super::scenario::{Law, Scenario};

/// `stop` was set while `H` was factorized.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Stopped;

/// LU with partial (row) pivoting of a square matrix.
#[derive(Debug, Clone)]
pub(crate) struct StoppableLu {
    lu: DMatrix<f64>,
    p: PermutationSequence<Dyn>,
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
        let mut p = PermutationSequence::identity_generic(Dyn(n));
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
                p.append_permutation(i, piv);
                matrix.columns_range_mut(..i).swap_rows(i, piv);
                gauss_step_swap(&mut matrix, diag, i, piv);
            } else {
                gauss_step(&mut matrix, diag, i);
            }
        }
        Some(StoppableLu { lu: matrix, p })
    }

    /// Solves `H y = b` in place, as nalgebra's `LU::solve_mut`; `false` (and `b`
    /// garbage) when `H` is singular.
    pub(crate) fn solve_mut(&self, b: &mut DVector<f64>) -> bool {
        self.p.permute_rows(b);
        let _ = self.lu.solve_lower_triangular_with_diag_mut(b, 1.0);
        self.lu.solve_upper_triangular_mut(b)
    }
}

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
        let mut a = DVector::from_fn(n, |i, _| (i as f64).sin());
        let mut b = a.clone();
        assert!(ours.solve_mut(&mut a));
        assert!(theirs.solve_mut(&mut b));
        let bits = |v: &DVector<f64>| v.iter().map(|x| x.to_bits()).collect::<std::vec::Vec<_>>();
        assert_eq!(bits(&a), bits(&b));
        assert_eq!(ours.lu, *theirs.lu_internal());
    }

    #[test]
    fn a_set_stop_flag_ends_it() {
        let h = DMatrix::<f64>::identity(5, 5);
        assert!(StoppableLu::new(h, &AtomicBool::new(true)).is_none());
    }
}
