//! A large swarm hard-coded (no expressions, no harness, no recording): the practical
//! speed limit of the swarm comparison in `benchmarks/run.py`, as `paper_hardcoded` is
//! for the paper's example.
//!
//! Same semantics as the harness under the `local` law (README, Semantics; the law:
//! docs/scenario.md, `[controller]`): the paper's leader, follower `i` with the paper's
//! dynamics `f_((i - 1) mod 4 + 1)`, RK4 with held controls, the `sinha2017` trigger
//! with the paper's numbers on the gap of the local sliding variable, broadcasts seen
//! from the next step on, zero offsets. Written as a Rust programmer would write it for
//! speed who knows that etsmc's elementary functions are SIMD kernels: the followers of
//! one kind contiguous (a permutation made once, before the clock starts), each step one
//! pass over blocks of `BLOCK` followers of one kind in which the RK4 stages apply the
//! block functions (`etsmc_core::expr::math::sin_each` and the others) to the whole
//! block, and the tick follows in the same pass on the block's new states (it reads only
//! the broadcasts of the previous tick, so no follower waits for another); time-only
//! terms once per stage, the tick's drift reused as the next step's first stage, chunks
//! of followers split over threads with rayon. The arithmetic is etsmc's, operation for
//! operation (sums in the same order, `cos(2 pi t)^2` as the product, the control as
//! `(v - r) * (1 / w) - f`), and each value of a block function has the bits of the
//! single-value function, so the two runs agree to the last bit.
//!
//! `cargo run --release -p etsmc-core --features sim --example swarm_hardcoded DIR STEPS DT THREADS`
//! reads the swarm from `DIR` (little-endian files written by `benchmarks/run.py`:
//! `i.u32`, `j.u32`, `w.f64` the edges `i <- j` with followers numbered 1..N, `pinning.f64`
//! and `x0.f64`), writes `x_final.f64` and `events.u64` there (in follower order), and
//! prints `{"seconds": .., "rk4_seconds": .., "agent_steps_per_second": .., "events": ..}`
//! (the stepping alone). The RK4 stages and the tick run in one pass, so `rk4_seconds`
//! is 0; with `FUSED=0` in the environment they run as two passes a step (the same
//! bits) and `rk4_seconds` is the RK4 passes' time. `AVX=0` runs the block code without
//! the AVX2 target feature (the block functions dispatch at run time either way).
use std::f64::consts::PI;
use std::path::Path;
use std::time::Instant;

use fearless_simd::{Avx2, Level, Simd};
use rayon::prelude::*;

// The paper's numbers only (no code) are shared with the harness; `tau = 0.5` is the
// `sqrt` of the reaching law below.
use etsmc_core::expr::math::{cbrt_each, cos, cos_each, exp, exp_each, sin, sin_each};
use etsmc_core::sim::preset::constants::{BETA, C0, C1, G1, G2, K};

/// Followers per rayon task.
const CHUNK: usize = 1024;
const _: () = assert!(CHUNK.is_multiple_of(BLOCK), "chunks of whole blocks");
/// Followers of one kind whose stage goes through the block functions at once.
const BLOCK: usize = 64;
const _: () = assert!(BLOCK <= 256, "a row within its block in a u8");

fn read(dir: &Path, name: &str) -> Vec<u8> {
    std::fs::read(dir.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn f64s(bytes: &[u8]) -> Vec<f64> {
    bytes
        .chunks_exact(8)
        .map(|b| f64::from_le_bytes(b.try_into().expect("8 bytes")))
        .collect()
}

fn u32s(bytes: &[u8]) -> Vec<u32> {
    bytes
        .chunks_exact(4)
        .map(|b| u32::from_le_bytes(b.try_into().expect("4 bytes")))
        .collect()
}

/// The time-only terms of the drifts at one stage time.
#[derive(Clone, Copy)]
struct Terms {
    t: f64,
    cos_2pi_t_sq: f64,
    cos_2pi_t: f64,
    cos_t: f64,
    exp_neg_t: f64,
}

impl Terms {
    fn at(t: f64) -> Terms {
        let c = cos(2.0 * PI * t);
        Terms {
            t,
            // `cos(2*pi*t)^2` as etsmc compiles `x ^ 2`: the product.
            cos_2pi_t_sq: c * c,
            cos_2pi_t: c,
            cos_t: cos(t),
            exp_neg_t: exp(-t),
        }
    }

    /// `y[l]` = the drift of a follower of kind `kind` (0..4) at state `y[l]`, for a
    /// block of followers of that kind.
    #[inline(always)]
    fn drift(&self, kind: usize, y: &mut Lanes) {
        match kind {
            0 => {
                sin_each(y);
                cbrt_each(y);
                for v in y.iter_mut() {
                    *v = 0.1 * *v + self.cos_2pi_t_sq + self.exp_neg_t;
                }
            }
            1 => {
                sin_each(y);
                for v in y.iter_mut() {
                    *v = 0.1 * *v + self.cos_2pi_t;
                }
            }
            2 => {
                let x = *y;
                let mut c = *y;
                cos_each(&mut c);
                sin_each(y);
                for ((v, &xl), &cl) in y.iter_mut().zip(&x).zip(&c) {
                    *v = -xl * self.cos_t - *v - cl;
                }
            }
            _ => {
                let mut e = [0.0; BLOCK];
                for (el, &xl) in e.iter_mut().zip(&*y) {
                    *el = -xl * self.t;
                }
                exp_each(&mut e);
                cos_each(&mut e);
                sin_each(y);
                for (v, &el) in y.iter_mut().zip(&e) {
                    *v += el;
                }
            }
        }
    }
}

/// `f()` compiled for AVX2 and FMA where `avx2` says the CPU has them (the block loops
/// four lanes wide; Rust fuses no multiply and add by itself, so the bits are those of
/// the plain build), else plainly.
#[inline(always)]
fn wide<R>(avx2: Option<Avx2>, f: impl FnOnce() -> R) -> R {
    match avx2 {
        Some(simd) => simd.vectorize(f),
        None => f(),
    }
}

fn leader_velocity(t: f64, x: f64) -> f64 {
    let u0 = 2.0 * cos(0.1 * PI * t) / (1.0 + exp(-t));
    u0 * cos(t) + 0.2 * sin(x)
}

/// The followers by position: kind `k` holds the positions `off[k]..off[k + 1]`, its
/// followers `k, k + 4, k + 8, ..` (0-based, in that order) first, then padding up to a
/// whole number of blocks (positions that no follower hears and whose tick is skipped:
/// every block is full and of one kind, and each lane of a block function is computed on
/// its own value, so the padding changes no follower's bits).
#[derive(Clone, Copy)]
struct Layout {
    off: [usize; 5],
    count: [usize; 4],
}

impl Layout {
    fn new(n: usize) -> Layout {
        let (mut off, mut count) = ([0; 5], [0; 4]);
        for k in 0..4 {
            count[k] = (n + 3 - k) / 4;
            off[k + 1] = off[k] + count[k].div_ceil(BLOCK) * BLOCK;
        }
        Layout { off, count }
    }

    /// Positions in all, a whole number of blocks.
    fn len(&self) -> usize {
        self.off[4]
    }

    /// The position of follower `i` (0-based).
    fn position(&self, i: usize) -> usize {
        self.off[i % 4] + i / 4
    }

    /// The follower (0-based) at position `p`, `None` for padding.
    fn follower(&self, p: usize) -> Option<usize> {
        let k = (0..4).rfind(|&k| self.off[k] <= p).expect("off[0] = 0");
        let r = p - self.off[k];
        (r < self.count[k]).then_some(4 * r + k)
    }

    /// The kind of the block at position `s` and how many of its lanes are followers.
    #[inline(always)]
    fn block(&self, s: usize) -> (usize, usize) {
        let k = (1..4).filter(|&k| self.off[k] <= s).count();
        (
            k,
            (self.off[k] + self.count[k]).saturating_sub(s).min(BLOCK),
        )
    }
}

/// The swarm, by position ([`Layout`]): the in-neighbour graph as CSR (a row's edges in
/// etsmc's order, their columns positions), the pinning gains, `d_i + b_i` and the
/// initial states.
pub struct HandSwarm {
    layout: Layout,
    start: Vec<usize>,
    col: Vec<u32>,
    row: Vec<u8>,
    wt: Vec<f64>,
    pin: Vec<f64>,
    weight: Vec<f64>,
    inv_weight: Vec<f64>,
    x0: Vec<f64>,
}

/// The end of a run (in follower order): follower states, the leader's, the held
/// controls, the events per follower, and the seconds of the stepping (all of it, and the
/// RK4 passes).
pub struct HandRun {
    pub x: Vec<f64>,
    pub u: Vec<f64>,
    pub x_leader: f64,
    pub events: Vec<u64>,
    pub seconds: f64,
    pub rk4_seconds: f64,
}

/// The values of one block of followers.
type Lanes = [f64; BLOCK];

/// What the tick of one step reads besides a follower's own rows.
struct Tick<'a> {
    start: &'a [usize],
    col: &'a [u32],
    /// The position of each edge's row within its block.
    row: &'a [u8],
    wt: &'a [f64],
    pin: &'a [f64],
    weight: &'a [f64],
    inv_weight: &'a [f64],
    /// The broadcasts of the previous tick, by position.
    old: &'a [[f64; 2]],
    xl: f64,
    v0: f64,
    threshold: f64,
}

/// The rows of one block at position `base`.
struct Rows<'a> {
    base: usize,
    x: &'a Lanes,
    u: &'a mut Lanes,
    /// The drifts at the tick's time.
    f: &'a Lanes,
    s_ref: &'a mut Lanes,
    events: &'a mut [u64; BLOCK],
    next: &'a mut [[f64; 2]; BLOCK],
}

/// The `BLOCK` values of `v` from `base` on.
#[inline(always)]
fn lanes(v: &[f64], base: usize) -> &Lanes {
    v[base..base + BLOCK].try_into().expect("a whole block")
}

impl Tick<'_> {
    /// The tick of one block; `first`: the tick at t = 0, where every follower fires.
    /// The neighbour sums edge by edge (a row's edges in order, so each sum runs in
    /// etsmc's order), then every lane's trigger and control without branches.
    #[inline(always)]
    fn run(&self, rows: Rows<'_>, first: bool) {
        let Rows {
            base,
            x,
            u,
            f,
            s_ref,
            events,
            next,
        } = rows;
        let (mut rx, mut rv) = ([0.0; BLOCK], [0.0; BLOCK]);
        let edges = self.start[base]..self.start[base + BLOCK];
        let (col, wt, row) = (
            &self.col[edges.clone()],
            &self.wt[edges.clone()],
            &self.row[edges],
        );
        for ((&j, &w), &r) in col.iter().zip(wt).zip(row) {
            let [bx, bv] = self.old[j as usize];
            let r = r as usize % BLOCK;
            rx[r] += w * bx;
            rv[r] += w * bv;
        }
        // The neighbours first, then the leader (if pinned): etsmc's order.
        let (pin, weight, inv_weight) = (
            lanes(self.pin, base),
            lanes(self.weight, base),
            lanes(self.inv_weight, base),
        );
        let old_own: &[[f64; 2]; BLOCK] = self.old[base..base + BLOCK]
            .try_into()
            .expect("a whole block");
        for l in 0..BLOCK {
            let pinned = pin[l] > 0.0;
            let rx = if pinned {
                rx[l] + pin[l] * self.xl
            } else {
                rx[l]
            };
            let rv = if pinned {
                rv[l] + pin[l] * self.v0
            } else {
                rv[l]
            };
            let sigma = weight[l] * x[l] - rx;
            let sigma_dot = weight[l] * (f[l] + u[l]) - rv;
            let fired = first
                || (G1 * (s_ref[l] - sigma) + G2 * sigma_dot * sigma_dot).abs() - self.threshold
                    >= 0.0;
            let r = K * sigma.abs().sqrt() * sigma.signum();
            let r = if sigma == 0.0 { 0.0 } else { r };
            let control = (rv - r) * inv_weight[l] - f[l];
            s_ref[l] = if fired { sigma } else { s_ref[l] };
            u[l] = if fired { control } else { u[l] };
            next[l] = if fired {
                [x[l], f[l] + control]
            } else {
                old_own[l]
            };
            events[l] += u64::from(fired);
        }
    }
}

/// One RK4 step of `dt` of a block of kind `kind` with held controls `u`, its first stage
/// the drifts `f` of the last tick; `b` and `c` the terms at the step's middle and end.
#[inline(always)]
fn rk4_block(kind: usize, (b, c): (&Terms, &Terms), dt: f64, x: &mut Lanes, u: &Lanes, f: &Lanes) {
    let h2 = 0.5 * dt;
    let (mut k1, mut k2, mut k3, mut y) = ([0.0; BLOCK], [0.0; BLOCK], [0.0; BLOCK], [0.0; BLOCK]);
    for l in 0..BLOCK {
        k1[l] = f[l] + u[l];
        y[l] = x[l] + h2 * k1[l];
    }
    b.drift(kind, &mut y);
    for l in 0..BLOCK {
        k2[l] = y[l] + u[l];
        y[l] = x[l] + h2 * k2[l];
    }
    b.drift(kind, &mut y);
    for l in 0..BLOCK {
        k3[l] = y[l] + u[l];
        y[l] = x[l] + dt * k3[l];
    }
    c.drift(kind, &mut y);
    for l in 0..BLOCK {
        let k4 = y[l] + u[l];
        x[l] += dt / 6.0 * (k1[l] + 2.0 * (k2[l] + k3[l]) + k4);
    }
}

impl HandSwarm {
    /// `edges`: `(i, j, a_ij)` with followers numbered 1..N, `i` hearing `j`, in the order
    /// the sums run (etsmc's: sorted by `(i, j)`).
    pub fn new(edges: &[(u32, u32, f64)], pin: Vec<f64>, x0: Vec<f64>) -> HandSwarm {
        let n = x0.len();
        let layout = Layout::new(n);
        let len = layout.len();
        let mut start = vec![0usize; len + 1];
        for &(i, _, _) in edges {
            start[layout.position(i as usize - 1) + 1] += 1;
        }
        for p in 0..len {
            start[p + 1] += start[p];
        }
        let mut fill = start.clone();
        let mut col = vec![0u32; edges.len()];
        let mut wt = vec![0.0; edges.len()];
        for &(i, j, a) in edges {
            let q = &mut fill[layout.position(i as usize - 1)];
            col[*q] = layout.position(j as usize - 1) as u32;
            wt[*q] = a;
            *q += 1;
        }
        let by_position = |v: &[f64]| -> Vec<f64> {
            (0..len)
                .map(|p| layout.follower(p).map_or(0.0, |i| v[i]))
                .collect()
        };
        let pin = by_position(&pin);
        // Padding: weight 1, so that its lanes stay finite.
        let weight: Vec<f64> = (0..len)
            .map(|p| match layout.follower(p) {
                Some(_) => wt[start[p]..start[p + 1]].iter().sum::<f64>() + pin[p],
                None => 1.0,
            })
            .collect();
        let mut row = vec![0u8; col.len()];
        for p in 0..len {
            row[start[p]..start[p + 1]].fill((p % BLOCK) as u8);
        }
        HandSwarm {
            layout,
            start,
            col,
            row,
            wt,
            pin,
            // `(v - r) * (1 / w)`: the same `1 / w` at every tick.
            inv_weight: weight.iter().map(|w| 1.0 / w).collect(),
            weight,
            x0: by_position(&x0),
        }
    }

    /// `steps` steps of `dt` on `threads` threads.
    pub fn run(&self, steps: usize, dt: f64, threads: usize) -> HandRun {
        let layout = self.layout;
        let len = layout.len();
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("thread pool");
        let mut x = self.x0.clone();
        let mut xl = 0.0f64;
        // The drifts at the last tick (the first RK4 stage of the next step).
        let mut fv = vec![0.0; len];
        let mut v0 = 0.0f64;
        let mut u = vec![0.0; len];
        let mut s_ref = vec![0.0; len];
        let mut events = vec![0u64; len];
        // Broadcasts (state, rate) before the first update: the initial states at rest.
        let mut published: Vec<[f64; 2]> = x.iter().map(|&v| [v, 0.0]).collect();
        let mut next = published.clone();
        let fused = std::env::var("FUSED").map(|v| v == "1").unwrap_or(true);
        let avx2 = match std::env::var("AVX").map(|v| v == "1").unwrap_or(true) {
            true => Level::new().as_avx2(),
            false => None,
        };

        let begin = Instant::now();
        let mut rk4_seconds = 0.0;
        pool.install(|| {
            for k in 0..=steps {
                let t = k as f64 * dt;
                let terms = Terms::at(t);
                let mid = if k > 0 {
                    let t0 = (k - 1) as f64 * dt;
                    let h2 = 0.5 * dt;
                    let l1 = v0;
                    let l2 = leader_velocity(t0 + h2, xl + h2 * l1);
                    let l3 = leader_velocity(t0 + h2, xl + h2 * l2);
                    let l4 = leader_velocity(t, xl + dt * l3);
                    xl += dt / 6.0 * (l1 + 2.0 * (l2 + l3) + l4);
                    Some(Terms::at(t0 + h2))
                } else {
                    None
                };
                v0 = leader_velocity(t, xl);
                if !fused && let Some(b) = &mid {
                    let rk4 = Instant::now();
                    x.par_chunks_mut(CHUNK)
                        .zip(u.par_chunks(CHUNK))
                        .zip(fv.par_chunks(CHUNK))
                        .enumerate()
                        .for_each(|(ci, ((xs, us), fs))| {
                            wide(
                                avx2,
                                #[inline(always)]
                                || {
                                    let blocks = xs.as_chunks_mut().0.iter_mut();
                                    let rows = blocks.zip(us.as_chunks().0).zip(fs.as_chunks().0);
                                    for (bi, ((xb, ub), fb)) in rows.enumerate() {
                                        let (kind, _) = layout.block(ci * CHUNK + bi * BLOCK);
                                        rk4_block(kind, (b, &terms), dt, xb, ub, fb);
                                    }
                                },
                            )
                        });
                    rk4_seconds += rk4.elapsed().as_secs_f64();
                }
                let tick = Tick {
                    start: &self.start,
                    col: &self.col,
                    row: &self.row,
                    wt: &self.wt,
                    pin: &self.pin,
                    weight: &self.weight,
                    inv_weight: &self.inv_weight,
                    old: &published,
                    xl,
                    v0,
                    threshold: C0 + C1 * (-BETA * t).exp(),
                };
                x.par_chunks_mut(CHUNK)
                    .zip(u.par_chunks_mut(CHUNK))
                    .zip(fv.par_chunks_mut(CHUNK))
                    .zip(s_ref.par_chunks_mut(CHUNK))
                    .zip(events.par_chunks_mut(CHUNK))
                    .zip(next.par_chunks_mut(CHUNK))
                    .enumerate()
                    .for_each(|(ci, (((((xs, us), fs), sr), ev), nx))| {
                        wide(
                            avx2,
                            #[inline(always)]
                            || {
                                let rows = (xs.as_chunks_mut().0.iter_mut())
                                    .zip(us.as_chunks_mut().0)
                                    .zip(fs.as_chunks_mut().0)
                                    .zip(sr.as_chunks_mut().0)
                                    .zip(ev.as_chunks_mut().0)
                                    .zip(nx.as_chunks_mut().0);
                                for (bi, (((((xb, ub), fb), sb), eb), nb)) in rows.enumerate() {
                                    let base = ci * CHUNK + bi * BLOCK;
                                    let (kind, _) = layout.block(base);
                                    if fused && let Some(b) = &mid {
                                        rk4_block(kind, (b, &terms), dt, xb, ub, fb);
                                    }
                                    *fb = *xb;
                                    terms.drift(kind, fb);
                                    let rows = Rows {
                                        base,
                                        x: xb,
                                        u: ub,
                                        f: fb,
                                        s_ref: sb,
                                        events: eb,
                                        next: nb,
                                    };
                                    tick.run(rows, k == 0);
                                }
                            },
                        )
                    });
                std::mem::swap(&mut published, &mut next);
            }
        });
        let seconds = begin.elapsed().as_secs_f64();
        let n = self.layout.count.iter().sum();
        let by_follower =
            |v: &[f64]| -> Vec<f64> { (0..n).map(|i| v[layout.position(i)]).collect() };
        HandRun {
            x: by_follower(&x),
            u: by_follower(&u),
            x_leader: xl,
            events: (0..n).map(|i| events[layout.position(i)]).collect(),
            seconds,
            rk4_seconds,
        }
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let dir = Path::new(args.get(1).expect("DIR"));
    let steps: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(1000);
    let dt: f64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(1e-3);
    let threads: usize = args.get(4).and_then(|s| s.parse().ok()).unwrap_or(1);
    let (ei, ej, ew) = (
        u32s(&read(dir, "i.u32")),
        u32s(&read(dir, "j.u32")),
        f64s(&read(dir, "w.f64")),
    );
    let edges: Vec<(u32, u32, f64)> = ei
        .iter()
        .zip(&ej)
        .zip(&ew)
        .map(|((&i, &j), &a)| (i, j, a))
        .collect();
    let swarm = HandSwarm::new(
        &edges,
        f64s(&read(dir, "pinning.f64")),
        f64s(&read(dir, "x0.f64")),
    );
    let out = swarm.run(steps, dt, threads);
    let bytes: Vec<u8> = out.x.iter().flat_map(|v| v.to_le_bytes()).collect();
    std::fs::write(dir.join("x_final.f64"), bytes).expect("x_final.f64");
    let bytes: Vec<u8> = out.events.iter().flat_map(|v| v.to_le_bytes()).collect();
    std::fs::write(dir.join("events.u64"), bytes).expect("events.u64");
    println!(
        "{{\"seconds\": {}, \"rk4_seconds\": {}, \"agent_steps_per_second\": {}, \"events\": {}, \"x_leader\": {:.17e}}}",
        out.seconds,
        out.rk4_seconds,
        (out.x.len() * steps) as f64 / out.seconds,
        out.events.iter().sum::<u64>(),
        out.x_leader
    );
}
