//! The communication graph: weighted in-neighbour lists, pinning, and the checks of
//! `Scenario::check` (reachability from the leader, eigenvalues of L, lambda_2).

use std::collections::VecDeque;
use std::format;
use std::string::String;
use std::vec;
use std::vec::Vec;

use nalgebra::DMatrix;

use super::error::SimError;

/// Above this many followers the eigenvalues of L of a graph with cycles are not
/// computed (nor `lambda_2`): the dense real Schur decomposition costs O(N^3), measured
/// 0.05 s at N = 300 but 0.5 s at 500 and 14 s at 2000 (`generators.swarm(N).check()`
/// on a shared 2-core VM), and a check must stay quick. Acyclic graphs are exact for
/// any N.
pub const EIGEN_LIMIT: usize = 300;

/// The most followers a graph holds: the graph and the event log number them by u32.
pub const MAX_FOLLOWERS: usize = u32::MAX as usize;

/// A directed graph among N followers plus the leader's pinning gains.
///
/// Stored as compressed rows: follower `i` receives from the followers
/// `cols[rows[i]..rows[i+1]]` with weights `weights[..]` (0-based follower indices).
#[derive(Debug, Clone, PartialEq)]
pub struct Graph {
    n: usize,
    rows: Vec<usize>,
    cols: Vec<usize>,
    /// The follower each edge enters (`receivers[e] = i` for `e` in row `i`), so that a
    /// pass over many rows' edges runs as one loop with no branch per row.
    receivers: Vec<u32>,
    weights: Vec<f64>,
    pinning: Vec<f64>,
    in_degree: Vec<f64>,
}

/// The graph report (`etsmc check`, `Scenario.check` in Python).
#[derive(Debug, Clone, PartialEq)]
pub struct GraphReport {
    /// `true` when every follower is reachable from the leader (H nonsingular).
    pub reachable: bool,
    /// Followers (1..N) not reachable from the leader.
    pub unreachable: Vec<usize>,
    /// Eigenvalues of L as (re, im), sorted by real part; empty above [`EIGEN_LIMIT`].
    pub eig_l: Vec<(f64, f64)>,
    /// Second smallest real part of eig(L); `None` for N = 1 or when eig(L) was not
    /// computed (a warning says why).
    pub lambda2: Option<f64>,
    /// Human-readable warnings (e.g. `beta` outside `(0, lambda_2)`).
    pub warnings: Vec<String>,
}

fn check_weight(field: String, w: f64) -> Result<f64, SimError> {
    if !w.is_finite() || w < 0.0 {
        return Err(SimError::config(
            field,
            format!("weights must be finite and >= 0, got {w}"),
        ));
    }
    Ok(w)
}

impl Graph {
    /// From a dense row-major N x N adjacency among followers (`a[i][j] > 0`: i receives
    /// from j) and N pinning gains.
    pub fn from_dense(n: usize, adjacency: &[f64], pinning: &[f64]) -> Result<Graph, SimError> {
        if n.checked_mul(n) != Some(adjacency.len()) {
            return Err(SimError::config(
                "graph.adjacency",
                format!(
                    "must be {n} x {n} for {n} followers, got {} entries",
                    adjacency.len()
                ),
            ));
        }
        let mut edges = Vec::new();
        for i in 0..n {
            for j in 0..n {
                let w = check_weight(format!("graph.adjacency[{i}][{j}]"), adjacency[i * n + j])?;
                if w > 0.0 {
                    edges.push((i, j, w));
                }
            }
        }
        Self::build(n, edges.into_iter(), pinning, "graph.adjacency")
    }

    /// The graph of `[graph]`'s links: a dense adjacency, an edge list, or neither (no
    /// links among the followers), with `pinning`.
    pub fn from_links(
        n: usize,
        adjacency: Option<&[f64]>,
        edges: Option<&[(usize, usize, f64)]>,
        pinning: &[f64],
    ) -> Result<Graph, SimError> {
        match (adjacency, edges) {
            (Some(a), None) => Self::from_dense(n, a, pinning),
            (None, Some(e)) => Self::from_edges(n, e, pinning),
            (None, None) => Self::from_edges(n, &[], pinning),
            (Some(_), Some(_)) => Err(SimError::config(
                "graph",
                "give either adjacency or edges, not both",
            )),
        }
    }

    /// From an edge list `(i, j, a_ij)` with 1-based follower numbers as in the frames
    /// (i receives from j), and N pinning gains.
    pub fn from_edges(
        n: usize,
        edges: &[(usize, usize, f64)],
        pinning: &[f64],
    ) -> Result<Graph, SimError> {
        let mut sorted = true;
        for (k, &(i, j, w)) in edges.iter().enumerate() {
            if i < 1 || i > n || j < 1 || j > n {
                return Err(SimError::config(
                    format!("graph.edges[{k}]"),
                    format!("followers are numbered 1..{n}, got [{i}, {j}]"),
                ));
            }
            check_weight(format!("graph.edges[{k}]"), w)?;
            sorted &= k == 0 || (edges[k - 1].0, edges[k - 1].1) <= (i, j);
        }
        let links = edges.iter().filter(|e| e.2 > 0.0);
        let zero_based = |&(i, j, w): &(usize, usize, f64)| (i - 1, j - 1, w);
        if sorted {
            // Read in place: a large edge list (a generator's, a file's) is not copied.
            return Self::build(n, links.map(zero_based), pinning, "graph.edges");
        }
        let mut own: Vec<_> = links.map(zero_based).collect();
        // Equal keys are an error in `build`, so an unstable sort gives the same CSR
        // as a stable one.
        own.sort_unstable_by_key(|e| (e.0, e.1));
        Self::build(n, own.into_iter(), pinning, "graph.edges")
    }

    /// The CSR of `sorted`, 0-based `(i, j, a_ij > 0)` in `(i, j)` order.
    fn build(
        n: usize,
        sorted: impl Iterator<Item = (usize, usize, f64)>,
        pinning: &[f64],
        field: &str,
    ) -> Result<Graph, SimError> {
        if n == 0 {
            return Err(SimError::config(
                "followers",
                "at least one follower is required",
            ));
        }
        if n > MAX_FOLLOWERS {
            return Err(SimError::config(
                "followers",
                format!(
                    "at most {MAX_FOLLOWERS} followers (numbered by u32 in the graph and the event log), got {n}"
                ),
            ));
        }
        if pinning.len() != n {
            return Err(SimError::config(
                "graph.pinning",
                format!(
                    "needs {n} entries (one per follower), got {}",
                    pinning.len()
                ),
            ));
        }
        for (i, &b) in pinning.iter().enumerate() {
            check_weight(format!("graph.pinning[{i}]"), b)?;
        }
        let mut rows = vec![0usize; n + 1];
        // At most this many links (a list's zero weights are skipped).
        let links = sorted.size_hint().1.unwrap_or(0);
        let mut cols = Vec::with_capacity(links);
        let mut receivers = Vec::with_capacity(links);
        let mut weights = Vec::with_capacity(links);
        let mut in_degree = vec![0.0; n];
        let mut last = None;
        for (i, j, w) in sorted {
            if i == j {
                return Err(SimError::config(
                    field,
                    format!("self-loop at follower {} (a_ii must be 0)", i + 1),
                ));
            }
            if last == Some((i, j)) {
                return Err(SimError::config(
                    field,
                    format!("edge [{}, {}] given twice", i + 1, j + 1),
                ));
            }
            debug_assert!(last < Some((i, j)), "build takes links in (i, j) order");
            last = Some((i, j));
            rows[i + 1] += 1;
            cols.push(j);
            receivers.push(i as u32); // i < n <= MAX_FOLLOWERS
            weights.push(w);
            in_degree[i] += w;
        }
        for i in 0..n {
            rows[i + 1] += rows[i];
        }
        Ok(Graph {
            n,
            rows,
            cols,
            receivers,
            weights,
            pinning: pinning.to_vec(),
            in_degree,
        })
    }

    /// Number of followers N.
    pub fn len(&self) -> usize {
        self.n
    }

    /// `true` if there are no followers (never, for a built graph).
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// Number of edges among followers.
    pub fn edge_count(&self) -> usize {
        self.cols.len()
    }

    /// In-neighbours of follower `i` (0-based): (0-based j, a_ij).
    #[inline]
    pub fn neighbours(&self, i: usize) -> impl Iterator<Item = (usize, f64)> + '_ {
        let r = self.rows[i]..self.rows[i + 1];
        self.cols[r.clone()]
            .iter()
            .copied()
            .zip(self.weights[r].iter().copied())
    }

    /// Row range of follower `i` in [`Graph::cols`] / [`Graph::weights`].
    #[inline]
    pub fn row(&self, i: usize) -> core::ops::Range<usize> {
        self.rows[i]..self.rows[i + 1]
    }

    /// Row starts: follower `i`'s row is `rows()[i]..rows()[i + 1]` ([`Graph::row`]).
    pub(crate) fn rows(&self) -> &[usize] {
        &self.rows
    }

    /// The receiving follower (0-based) of every edge of [`Graph::cols`].
    pub(crate) fn receivers(&self) -> &[u32] {
        &self.receivers
    }

    /// Column indices (0-based senders) of all rows.
    pub fn cols(&self) -> &[usize] {
        &self.cols
    }

    /// Weights of all rows.
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// Pinning gains `b_i`.
    pub fn pinning(&self) -> &[f64] {
        &self.pinning
    }

    /// In-degrees `d_i = sum_j a_ij`.
    pub fn in_degree(&self) -> &[f64] {
        &self.in_degree
    }

    /// Out-lists in compressed rows: `j -> i` for every `i` that receives from `j`, as
    /// `(rows, targets)` with the targets of `j` in `targets[rows[j]..rows[j + 1]]`.
    fn out_lists(&self) -> (Vec<usize>, Vec<usize>) {
        let mut out_rows = vec![0usize; self.n + 1];
        for &j in &self.cols {
            out_rows[j + 1] += 1;
        }
        for i in 0..self.n {
            out_rows[i + 1] += out_rows[i];
        }
        let mut fill = out_rows.clone();
        let mut out = vec![0usize; self.cols.len()];
        for i in 0..self.n {
            for k in self.row(i) {
                let j = self.cols[k];
                out[fill[j]] = i;
                fill[j] += 1;
            }
        }
        (out_rows, out)
    }

    /// Followers (1..N) that no path from the leader reaches.
    pub fn unreachable(&self) -> Vec<usize> {
        let (out_rows, out) = self.out_lists();
        let mut seen = vec![false; self.n];
        let mut queue = VecDeque::new();
        for (i, &b) in self.pinning.iter().enumerate() {
            if b > 0.0 {
                seen[i] = true;
                queue.push_back(i);
            }
        }
        while let Some(j) = queue.pop_front() {
            for &i in &out[out_rows[j]..out_rows[j + 1]] {
                if !seen[i] {
                    seen[i] = true;
                    queue.push_back(i);
                }
            }
        }
        (0..self.n).filter(|&i| !seen[i]).map(|i| i + 1).collect()
    }

    /// Fails with [`SimError::Unreachable`] naming the followers the leader cannot reach.
    pub fn require_reachable(&self) -> Result<(), SimError> {
        let followers = self.unreachable();
        if followers.is_empty() {
            Ok(())
        } else {
            Err(SimError::Unreachable { followers })
        }
    }

    /// Dense Laplacian `L = D - A`.
    pub fn laplacian(&self) -> DMatrix<f64> {
        let mut l = DMatrix::zeros(self.n, self.n);
        for i in 0..self.n {
            l[(i, i)] = self.in_degree[i];
            for (j, w) in self.neighbours(i) {
                l[(i, j)] -= w;
            }
        }
        l
    }

    /// Dense `H = L + B`.
    pub fn h_matrix(&self) -> DMatrix<f64> {
        let mut h = self.laplacian();
        for i in 0..self.n {
            h[(i, i)] += self.pinning[i];
        }
        h
    }

    /// `true` when the graph among followers has no directed cycle.
    pub fn is_acyclic(&self) -> bool {
        // Kahn's algorithm on "j -> i when i receives from j".
        let mut indeg: Vec<usize> = (0..self.n).map(|i| self.row(i).len()).collect();
        let (out_rows, out) = self.out_lists();
        let mut ready: Vec<usize> = (0..self.n).filter(|&i| indeg[i] == 0).collect();
        let mut seen = 0;
        while let Some(j) = ready.pop() {
            seen += 1;
            for &i in &out[out_rows[j]..out_rows[j + 1]] {
                indeg[i] -= 1;
                if indeg[i] == 0 {
                    ready.push(i);
                }
            }
        }
        seen == self.n
    }

    /// Eigenvalues of L as (re, im). For an acyclic graph L is triangular in a
    /// topological order, so they are the in-degrees, exactly and for any N. Otherwise a
    /// real Schur decomposition with an iteration cap (up to [`EIGEN_LIMIT`] followers);
    /// the error says why none are given.
    pub fn laplacian_eigenvalues(&self) -> Result<Vec<(f64, f64)>, String> {
        if self.is_acyclic() {
            return Ok(self.in_degree.iter().map(|&d| (d, 0.0)).collect());
        }
        if self.n > EIGEN_LIMIT {
            return Err(format!(
                "eig(L) and lambda_2 not computed: the graph has cycles and N = {} > {EIGEN_LIMIT} followers, and the dense eigenvalue decomposition costs O(N^3) time (0.5 s at N = 500, 14 s at N = 2000)",
                self.n
            ));
        }
        let max_iter = 200 * self.n + 1000;
        match nalgebra::linalg::Schur::try_new(self.laplacian(), 1e-14, max_iter) {
            Some(schur) => Ok(schur
                .complex_eigenvalues()
                .iter()
                .map(|c| (clean(c.re), clean(c.im)))
                .collect()),
            None => Err(format!(
                "eig(L) not computed: the Schur iteration did not converge in {max_iter} iterations"
            )),
        }
    }

    /// The graph report (README, Semantics). `beta`, if given, is checked against
    /// `(0, lambda_2(L))` and a warning is added when it is outside.
    pub fn report(&self, beta: Option<f64>) -> GraphReport {
        let unreachable = self.unreachable();
        let mut warnings = Vec::new();
        let mut eig_l = Vec::new();
        let mut lambda2 = None;
        match self.laplacian_eigenvalues() {
            Ok(mut ev) => {
                ev.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
                if ev.len() >= 2 {
                    lambda2 = Some(ev[1].0);
                }
                eig_l = ev;
            }
            Err(why) => warnings.push(why),
        }
        if !unreachable.is_empty() {
            warnings.push(format!(
                "followers {unreachable:?} are not reachable from the leader (H singular)"
            ));
        }
        if let Some(beta) = beta
            && let Some(lambda2) = lambda2.filter(|l| l.is_finite())
            // lambda_2 of a defective L (Jordan blocks, as in the paper's graph) carries
            // errors of order sqrt(eps); a beta that close to lambda_2 counts as equal.
            && !(beta > 0.0 && beta < lambda2 - 1e-6 * lambda2.abs().max(1.0))
        {
            warnings.push(format!(
                "trigger.beta = {beta} is not in (0, lambda_2(L)) = (0, {lambda2:.6}) as the paper requires (eq. 27); the paper's own example has beta = lambda_2 = 1"
            ));
        }
        GraphReport {
            reachable: unreachable.is_empty(),
            unreachable,
            eig_l,
            lambda2,
            warnings,
        }
    }
}

/// Rounds eigenvalue noise (|x| < 1e-12) to 0 so reports read cleanly.
fn clean(x: f64) -> f64 {
    if x.abs() < 1e-12 { 0.0 } else { x }
}
