//! The sweep of `benchmarks/run.py --only sweep` hard-coded (no expressions, no harness,
//! no recording): the practical speed limit (h) of the sweep comparison, as
//! `paper_hardcoded` (c) is for the paper's example.
//!
//! Runs of the paper's example that differ only in the gain `K` (README, Semantics: RK4
//! with held controls, the `paper` law, `sinha2017` on the tracking-error level,
//! simultaneous updates), written as a Rust programmer would write them for speed: a
//! block of `L` runs advanced together, the four followers' states as `[agent][lane]`
//! arrays, the state-dependent elementary functions applied to whole blocks
//! (`etsmc_core::expr::math::*_each`: each value the bits of the single-value function,
//! in any lane), the leader (the same in every run: it has no control) and the
//! time-only terms once per stage for the block, the tick's drift reused as the next
//! step's first stage, `H = L + B` (the same in every run) factorized once and the
//! solves of a block's runs done side by side, blocks spread over threads with rayon.
//! The arithmetic is etsmc's, operation for operation (as in `paper_hardcoded`; the
//! reaching law's `|s|^0.5` through `sqrt` as etsmc's `ReachingLaw` computes it, the
//! solve as nalgebra's LU substitutions), so every run ends in the bits etsmc's sweep
//! gives it (`tests/hand_sweep.rs`).
//!
//! `cargo run --release -p etsmc-core --features sim --example sweep_hardcoded RUNS|DIR T DT THREADS [LANES]`
//! runs `RUNS` runs with `K = 5 + 25 j / (RUNS - 1)`, or the gains of `DIR/k.f64`
//! (little-endian, written by `benchmarks/run.py`; the ends are written there:
//! `events.u64`, the events of each run's followers, and `x_final.f64`, each run's
//! states, leader first), `LANES` (4, 8 or 16; default 16) runs per block, and prints
//! `{"seconds": .., "runs": .., "runs_per_second": .., "lanes": .., "threads": .., "events": ..}`
//! (the stepping alone).
use std::f64::consts::PI;
use std::path::Path;
use std::time::Instant;

use fearless_simd::{Level, Simd, dispatch};
use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;

use etsmc_core::expr::math::{cbrt_each, cos, cos_each, exp, exp_each, sin, sin_each};
// The paper's numbers only (no code) are shared with the harness.
use etsmc_core::sim::preset::constants::{ADJACENCY, BETA, C0, C1, G1, G2, PINNING, TAU, X0};

/// Followers.
const N: usize = 4;

/// The time-only terms of the drifts at one stage time, the same for every run.
#[derive(Clone, Copy)]
struct Terms {
    t: f64,
    cos_2pi_t_sq: f64,
    cos_2pi_t: f64,
    cos_t: f64,
    exp_neg_t: f64,
    u0: f64,
}

impl Terms {
    fn at(t: f64) -> Terms {
        let c = cos(2.0 * PI * t);
        let exp_neg_t = exp(-t);
        Terms {
            t,
            // `cos(2*pi*t)^2` as etsmc compiles `x ^ 2`: the product.
            cos_2pi_t_sq: c * c,
            cos_2pi_t: c,
            cos_t: cos(t),
            exp_neg_t,
            u0: 2.0 * cos(0.1 * PI * t) / (1.0 + exp_neg_t),
        }
    }

    /// The leader's velocity at its state `x`.
    fn leader(&self, x: f64) -> f64 {
        self.u0 * self.cos_t + 0.2 * sin(x)
    }
}

/// What every run of the sweep shares, step by step: the time-only terms at each step's
/// midpoint and end, the leader's state and velocity at each tick (the leader has no
/// control: its trajectory is the same in every run) and the triggers' thresholds.
struct Shared {
    /// `mid[k]`, `end[k]`: the terms at `t_k - dt / 2` and `t_k` (`mid[0]` unused).
    mid: Vec<Terms>,
    end: Vec<Terms>,
    xl: Vec<f64>,
    v0: Vec<f64>,
    threshold: Vec<f64>,
}

impl Shared {
    /// Ticks `0..=steps` of `dt`: the leader's RK4 as the runs' own.
    fn new(steps: usize, dt: f64) -> Shared {
        let h2 = 0.5 * dt;
        let end: Vec<Terms> = (0..=steps).map(|k| Terms::at(k as f64 * dt)).collect();
        let mid: Vec<Terms> = (0..=steps)
            .map(|k| Terms::at(k.saturating_sub(1) as f64 * dt + h2))
            .collect();
        let (mut xl, mut v0) = (vec![X0[0]], vec![end[0].leader(X0[0])]);
        for k in 1..=steps {
            let (x, l1, b, c) = (xl[k - 1], v0[k - 1], &mid[k], &end[k]);
            let l2 = b.leader(x + h2 * l1);
            let l3 = b.leader(x + h2 * l2);
            let l4 = c.leader(x + dt * l3);
            let x = x + dt / 6.0 * (l1 + 2.0 * (l2 + l3) + l4);
            xl.push(x);
            v0.push(c.leader(x));
        }
        let threshold = end.iter().map(|c| C0 + C1 * (-BETA * c.t).exp()).collect();
        Shared {
            mid,
            end,
            xl,
            v0,
            threshold,
        }
    }
}

/// `[follower][lane]`: one value per follower of each run of a block.
type Lanes<const L: usize> = [[f64; L]; N];

/// The work areas of the block functions.
struct Scratch<const L: usize> {
    sin: Lanes<L>,
    cbrt: [f64; L],
    /// `cos(x_3)` and `cos(exp(-x_4 t))`.
    cos: [[f64; L]; 2],
}

/// The followers' drifts (without controls) at the states `x` of a block: every
/// elementary function of a state applied to the whole block at once.
#[inline(always)]
fn drifts<const L: usize>(tm: &Terms, x: &Lanes<L>, out: &mut Lanes<L>, w: &mut Scratch<L>) {
    w.sin = *x;
    sin_each(w.sin.as_flattened_mut());
    w.cbrt = w.sin[0];
    cbrt_each(&mut w.cbrt);
    w.cos[0] = x[2];
    for (e, &x4) in w.cos[1].iter_mut().zip(&x[3]) {
        *e = -x4 * tm.t;
    }
    exp_each(&mut w.cos[1]);
    cos_each(w.cos.as_flattened_mut());
    for l in 0..L {
        out[0][l] = 0.1 * w.cbrt[l] + tm.cos_2pi_t_sq + tm.exp_neg_t;
        out[1][l] = 0.1 * w.sin[1][l] + tm.cos_2pi_t;
        out[2][l] = -x[2][l] * tm.cos_t - w.sin[2][l] - w.cos[0][l];
        out[3][l] = w.sin[3][l] + w.cos[1][l];
    }
}

/// The `paper` law's graph, the same in every run: the rows of `H = L + B` as the sliding
/// variables read them and the LU factors of `H` (nalgebra's, with partial pivoting, as
/// etsmc's solve uses them).
pub struct Law {
    /// `d_i + b_i`.
    diag: [f64; N],
    /// Follower `i`'s in-neighbours `(j, a_ij)`, by `j`.
    rows: [Vec<(usize, f64)>; N],
    /// The pivoting's order: row `r` of the permuted right-hand side is row `perm[r]`.
    perm: [usize; N],
    /// `L` (unit diagonal) below the diagonal and `U` on and above it: `lu[r][c]`.
    lu: [[f64; N]; N],
}

impl Law {
    /// The paper's graph: `ADJACENCY` (row-major, `a_ij > 0`: i receives from j) and
    /// `PINNING`.
    pub fn paper() -> Law {
        let a = |i: usize, j: usize| ADJACENCY[i * N + j];
        let rows = std::array::from_fn(|i| {
            (0..N)
                .filter(|&j| a(i, j) != 0.0)
                .map(|j| (j, a(i, j)))
                .collect::<Vec<_>>()
        });
        let diag: [f64; N] =
            std::array::from_fn(|i| rows[i].iter().map(|&(_, w)| w).sum::<f64>() + PINNING[i]);
        // H = L + B as etsmc's graph builds it: `d_i + b_i` on the diagonal, `0 - a_ij`
        // off it.
        let h = DMatrix::from_fn(N, N, |i, j| if i == j { diag[i] } else { 0.0 - a(i, j) });
        let lu = h.lu();
        let (l, u) = (lu.l(), lu.u());
        let mut order = DVector::from_fn(N, |r, _| r as f64);
        lu.p().permute_rows(&mut order);
        Law {
            diag,
            rows,
            perm: std::array::from_fn(|r| order[r] as usize),
            lu: std::array::from_fn(|r| {
                std::array::from_fn(|c| if r > c { l[(r, c)] } else { u[(r, c)] })
            }),
        }
    }

    /// Solves `H y = b` for every lane of `b` in place, as nalgebra's `LU::solve_mut`
    /// (etsmc's solve): the row swaps, `L`'s forward substitution by columns, then `U`'s
    /// backward one, every product taken (the zeros too).
    #[inline(always)]
    fn solve<const L: usize>(&self, b: &mut Lanes<L>) {
        let mut y: Lanes<L> = std::array::from_fn(|r| b[self.perm[r]]);
        for c in 0..N {
            let pivot = y[c];
            for (row, lu) in y[c + 1..].iter_mut().zip(&self.lu[c + 1..]) {
                let l = lu[c];
                for (v, &p) in row.iter_mut().zip(&pivot) {
                    *v -= p * l;
                }
            }
        }
        for c in (0..N).rev() {
            let d = self.lu[c][c];
            for v in &mut y[c] {
                *v /= d;
            }
            let pivot = y[c];
            for (row, lu) in y[..c].iter_mut().zip(&self.lu[..c]) {
                let u = lu[c];
                for (v, &p) in row.iter_mut().zip(&pivot) {
                    *v -= p * u;
                }
            }
        }
        *b = y;
    }
}

/// The end of a run: its states (leader first) and its followers' events (the initial
/// sample included).
#[derive(Clone, Copy, Debug)]
pub struct RunEnd {
    pub x: [f64; N + 1],
    pub events: [u64; N],
}

/// `L` runs (the gains `k`) advanced together.
struct Block<'a, const L: usize> {
    law: &'a Law,
    shared: &'a Shared,
    k: [f64; L],
    x: Lanes<L>,
    /// The drifts at the last tick.
    f: Lanes<L>,
    u: Lanes<L>,
    events: [[u64; L]; N],
    w: Scratch<L>,
}

impl<'a, const L: usize> Block<'a, L> {
    fn new(law: &'a Law, shared: &'a Shared, k: [f64; L]) -> Self {
        Block {
            law,
            shared,
            k,
            x: std::array::from_fn(|i| [X0[i + 1]; L]),
            f: [[0.0; L]; N],
            u: [[0.0; L]; N],
            events: [[0; L]; N],
            w: Scratch {
                sin: [[0.0; L]; N],
                cbrt: [0.0; L],
                cos: [[0.0; L]; 2],
            },
        }
    }

    /// The followers' step to tick `k` (`k >= 1`).
    #[inline(always)]
    fn rk4(&mut self, k: usize, dt: f64) {
        let h2 = 0.5 * dt;
        let (b, c) = (&self.shared.mid[k], &self.shared.end[k]);
        let (x, u) = (&mut self.x, &self.u);
        let mut k1: Lanes<L> = [[0.0; L]; N];
        let (mut k2, mut k3, mut k4, mut s) = (k1, k1, k1, k1);
        for i in 0..N {
            for l in 0..L {
                k1[i][l] = self.f[i][l] + u[i][l];
                s[i][l] = x[i][l] + h2 * k1[i][l];
            }
        }
        drifts(b, &s, &mut k2, &mut self.w);
        for i in 0..N {
            for l in 0..L {
                k2[i][l] += u[i][l];
                s[i][l] = x[i][l] + h2 * k2[i][l];
            }
        }
        drifts(b, &s, &mut k3, &mut self.w);
        for i in 0..N {
            for l in 0..L {
                k3[i][l] += u[i][l];
                s[i][l] = x[i][l] + dt * k3[i][l];
            }
        }
        drifts(c, &s, &mut k4, &mut self.w);
        for i in 0..N {
            for l in 0..L {
                k4[i][l] += u[i][l];
                x[i][l] += dt / 6.0 * (k1[i][l] + 2.0 * (k2[i][l] + k3[i][l]) + k4[i][l]);
            }
        }
    }

    /// Tick `k`: the drifts, the triggers, and the new controls of the runs' followers
    /// that fired (at `k = 0`, the initial sample, every follower fires).
    #[inline(always)]
    fn tick(&mut self, k: usize) {
        let sh = self.shared;
        drifts(&sh.end[k], &self.x, &mut self.f, &mut self.w);
        let (xl, v0, threshold) = (sh.xl[k], sh.v0[k], sh.threshold[k]);
        let mut e: Lanes<L> = [[0.0; L]; N];
        let mut fired = [[k == 0; L]; N];
        let mut any = k == 0;
        for i in 0..N {
            for l in 0..L {
                e[i][l] = self.x[i][l] - xl;
                let ed = self.f[i][l] + self.u[i][l] - v0;
                if k > 0 {
                    fired[i][l] = (G1 * e[i][l] + G2 * ed * ed).abs() - threshold >= 0.0;
                    any |= fired[i][l];
                }
            }
        }
        if !any {
            return;
        }
        // The right-hand sides of every run of the block (a run without an event keeps
        // its controls: its solution is not used).
        let law = self.law;
        let mut r: Lanes<L> = [[0.0; L]; N];
        for i in 0..N {
            let mut sigma = [0.0; L];
            for l in 0..L {
                sigma[l] = law.diag[i] * e[i][l];
            }
            for &(j, a) in &law.rows[i] {
                for l in 0..L {
                    sigma[l] -= a * e[j][l];
                }
            }
            for l in 0..L {
                let s = sigma[l];
                let sign = if s > 0.0 {
                    1.0
                } else if s < 0.0 {
                    -1.0
                } else {
                    0.0
                };
                let reach = self.k[l] * s.abs().sqrt() * sign;
                let reach = if s == 0.0 { 0.0 } else { reach };
                r[i][l] = reach + self.f[i][l] - v0;
            }
        }
        law.solve(&mut r);
        for i in 0..N {
            for l in 0..L {
                if fired[i][l] {
                    self.u[i][l] = -r[i][l];
                }
                self.events[i][l] += u64::from(fired[i][l]);
            }
        }
    }

    /// Ticks `0..=steps` of `dt`, compiled for the SIMD level of `_simd` (the CPU's best:
    /// wider vectors for the arithmetic between the block functions, the same operations,
    /// none fused).
    #[inline(always)]
    fn run<S: Simd>(&mut self, _simd: S, steps: usize, dt: f64) {
        self.tick(0);
        for step in 1..=steps {
            self.rk4(step, dt);
            self.tick(step);
        }
    }

    /// The first `n` runs' ends at tick `k`.
    fn ends(&self, n: usize, k: usize) -> impl Iterator<Item = RunEnd> + '_ {
        let xl = self.shared.xl[k];
        (0..n).map(move |l| RunEnd {
            x: std::array::from_fn(|a| if a == 0 { xl } else { self.x[a - 1][l] }),
            events: std::array::from_fn(|i| self.events[i][l]),
        })
    }
}

/// The runs of the gains `ks`, `0..=steps` ticks of `dt` each, in blocks of `L` (the
/// last block's spare lanes repeat its last gain), on `threads` threads.
pub fn sweep<const L: usize>(ks: &[f64], steps: usize, dt: f64, threads: usize) -> Vec<RunEnd> {
    const { assert!(TAU == 0.5, "the reaching law is written with sqrt") };
    let law = Law::paper();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool");
    pool.install(|| {
        let shared = Shared::new(steps, dt);
        ks.par_chunks(L)
            .flat_map_iter(|chunk| {
                let k = std::array::from_fn(|l| chunk[l.min(chunk.len() - 1)]);
                let mut block = Block::<L>::new(&law, &shared, k);
                dispatch!(Level::new(), simd => block.run(simd, steps, dt));
                block.ends(chunk.len(), steps).collect::<Vec<_>>()
            })
            .collect()
    })
}

/// [`sweep`] with `lanes` runs per block (4, 8 or 16).
pub fn sweep_lanes(ks: &[f64], steps: usize, dt: f64, threads: usize, lanes: usize) -> Vec<RunEnd> {
    match lanes {
        4 => sweep::<4>(ks, steps, dt, threads),
        8 => sweep::<8>(ks, steps, dt, threads),
        16 => sweep::<16>(ks, steps, dt, threads),
        _ => panic!("LANES: {lanes} is not 4, 8 or 16"),
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let what = args.get(1).map_or("2000", String::as_str);
    let t_end: f64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(10.0);
    let dt: f64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(1e-3);
    let threads: usize = args.get(4).and_then(|s| s.parse().ok()).unwrap_or(1);
    let lanes: usize = args.get(5).and_then(|s| s.parse().ok()).unwrap_or(16);
    let (ks, dir): (Vec<f64>, Option<&Path>) = match what.parse::<usize>() {
        Ok(runs) => (
            (0..runs)
                .map(|j| 5.0 + 25.0 * j as f64 / (runs.max(2) - 1) as f64)
                .collect(),
            None,
        ),
        Err(_) => {
            let dir = Path::new(what);
            let bytes = std::fs::read(dir.join("k.f64")).unwrap_or_else(|e| panic!("k.f64: {e}"));
            let ks = bytes
                .chunks_exact(8)
                .map(|b| f64::from_le_bytes(b.try_into().expect("8 bytes")))
                .collect();
            (ks, Some(dir))
        }
    };
    let steps = (t_end / dt).round() as usize;
    let start = Instant::now();
    let ends = sweep_lanes(&ks, steps, dt, threads, lanes);
    let seconds = start.elapsed().as_secs_f64();
    if let Some(dir) = dir {
        let x: Vec<u8> = ends
            .iter()
            .flat_map(|r| r.x)
            .flat_map(f64::to_le_bytes)
            .collect();
        std::fs::write(dir.join("x_final.f64"), x).expect("x_final.f64");
        let ev: Vec<u8> = ends
            .iter()
            .flat_map(|r| r.events)
            .flat_map(u64::to_le_bytes)
            .collect();
        std::fs::write(dir.join("events.u64"), ev).expect("events.u64");
    }
    println!(
        "{{\"seconds\": {seconds}, \"runs\": {}, \"runs_per_second\": {}, \"lanes\": {lanes}, \"threads\": {threads}, \"events\": {}}}",
        ks.len(),
        ks.len() as f64 / seconds,
        ends.iter().flat_map(|r| r.events).sum::<u64>()
    );
}
