//! An edge list read in place (sorted by `(i, j)`) and one sorted first give the same
//! graph, as the dense adjacency of the same links does; both refuse an edge given twice.
#![cfg(feature = "sim")]

use etsmc_core::sim::Graph;

/// A ring with chords on 6 followers, with a zero weight (not a link), in `(i, j)` order.
fn sorted_edges() -> Vec<(usize, usize, f64)> {
    let mut e = Vec::new();
    for i in 1..=6 {
        for j in [i % 6 + 1, (i + 2) % 6 + 1] {
            if j != i {
                e.push((i, j, 0.5 + i as f64 * 0.1 + j as f64 * 0.01));
            }
        }
    }
    e.push((3, 1, 0.0));
    e.sort_by_key(|x| (x.0, x.1));
    e
}

fn dense(edges: &[(usize, usize, f64)], n: usize) -> Vec<f64> {
    let mut a = vec![0.0; n * n];
    for &(i, j, w) in edges {
        a[(i - 1) * n + (j - 1)] = w;
    }
    a
}

#[test]
fn sorted_unsorted_and_dense_agree() {
    let pin = [1.0, 0.0, 0.0, 2.0, 0.0, 0.0];
    let sorted = sorted_edges();
    let mut shuffled = sorted.clone();
    shuffled.reverse();
    shuffled.swap(1, 4);
    let a = Graph::from_edges(6, &sorted, &pin).unwrap();
    let b = Graph::from_edges(6, &shuffled, &pin).unwrap();
    let c = Graph::from_dense(6, &dense(&sorted, 6), &pin).unwrap();
    assert_eq!(a, b);
    assert_eq!(a, c);
    // The zero weight is no link; the in-degree sums row by row.
    assert_eq!(a.edge_count(), sorted.len() - 1);
    for i in 0..6 {
        let row: f64 = sorted.iter().filter(|e| e.0 == i + 1).map(|e| e.2).sum();
        assert_eq!(a.in_degree()[i], row);
        let got: Vec<(usize, f64)> = a.neighbours(i).collect();
        let want: Vec<(usize, f64)> = sorted
            .iter()
            .filter(|e| e.0 == i + 1 && e.2 > 0.0)
            .map(|e| (e.1 - 1, e.2))
            .collect();
        assert_eq!(got, want);
    }
}

#[test]
fn an_edge_given_twice_is_refused_sorted_or_not() {
    let pin = [1.0; 6];
    let mut sorted = sorted_edges();
    sorted.insert(3, sorted[2]);
    let mut shuffled = sorted.clone();
    shuffled.reverse();
    for e in [&sorted, &shuffled] {
        let err = Graph::from_edges(6, e, &pin).unwrap_err().to_string();
        assert!(err.contains("given twice"), "{err}");
    }
}

#[test]
fn a_self_loop_is_refused_sorted_or_not() {
    let pin = [1.0; 6];
    let mut sorted = sorted_edges();
    sorted.push((6, 6, 1.0));
    let mut shuffled = sorted.clone();
    shuffled.reverse();
    for e in [&sorted, &shuffled] {
        let err = Graph::from_edges(6, e, &pin).unwrap_err().to_string();
        assert!(err.contains("self-loop at follower 6"), "{err}");
    }
}
