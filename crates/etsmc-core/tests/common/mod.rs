//! Scaffolding shared by the integration tests (each test file is its own crate and
//! takes what it needs with `mod common;`).
#![allow(dead_code)]

/// Followers 1..n on a chain (follower i + 1 hears i) with a chord of weight 0.5 from
/// every fifth follower, and followers 1, 1 + `pin_every`, ... pinned: the edge list
/// `(i, j, a_ij)` and the pinning gains.
pub fn chain_with_chords(n: usize, pin_every: usize) -> (Vec<(usize, usize, f64)>, Vec<f64>) {
    let mut edges = Vec::new();
    for i in 1..n {
        edges.push((i + 1, i, 1.0));
        if i % 5 == 0 {
            edges.push((i + 1, (i * 37) % i + 1, 0.5));
        }
    }
    let mut pinning = vec![0.0; n];
    for p in pinning.iter_mut().step_by(pin_every) {
        *p = 1.0;
    }
    (edges, pinning)
}
