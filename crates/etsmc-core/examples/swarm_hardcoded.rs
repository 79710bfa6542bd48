//! A large swarm hard-coded (no expressions, no harness, no recording): the practical
//! speed limit of the swarm comparison in `benchmarks/run.py`, as `paper_hardcoded` is
//! for the paper's example.
//!
//! Same semantics as the harness under the `local` law (README, Semantics; the law:
//! docs/scenario.md, `[controller]`): the paper's leader, follower `i` with the paper's
//! dynamics `f_((i - 1) mod 4 + 1)`, RK4 with held controls, the `sinha2017` trigger
//! with the paper's numbers on the gap of the local sliding variable, broadcasts seen
//! from the next step on, zero offsets. Written as a Rust programmer would write it for
//! speed: time-only terms once per stage, the tick's drift reused as the next step's
//! first stage, each agent's four stages in one pass, agents split over threads with
//! rayon. The arithmetic is etsmc's, operation for operation (sums in the same order,
//! `cos(2 pi t)^2` through `pow`, the control as
//! `(v - r) * (1 / w) - f`), so the two runs agree to the last bit.
//!
//! `cargo run --release -p etsmc-core --features sim --example swarm_hardcoded DIR STEPS DT THREADS`
//! reads the swarm from `DIR` (little-endian files written by `benchmarks/run.py`:
//! `i.u32`, `j.u32`, `w.f64` the edges `i <- j` with followers numbered 1..N, `pinning.f64`
//! and `x0.f64`), writes `x_final.f64` and `events.u64` there, and prints
//! `{"seconds": .., "rk4_seconds": .., "agent_steps_per_second": .., "events": ..}` (the
//! stepping alone; `rk4_seconds` of it the RK4 passes, the rest the ticks).
use std::f64::consts::PI;
use std::path::Path;
use std::time::Instant;

use rayon::prelude::*;

// The paper's numbers only (no code) are shared with the harness; `tau = 0.5` is the
// `sqrt` of the reaching law below.
use etsmc_core::expr::math::{cbrt, cos, exp, pow, sin};
use etsmc_core::sim::preset::constants::{BETA, C0, C1, G1, G2, K};

const CHUNK: usize = 1024;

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
            // `cos(2*pi*t)^2` as etsmc evaluates `^`: through `pow`, which may differ from
            // `c * c` in the last bit.
            cos_2pi_t_sq: pow(c, 2.0),
            cos_2pi_t: c,
            cos_t: cos(t),
            exp_neg_t: exp(-t),
        }
    }

    /// The drift of a follower of kind `kind` (0..4) at state `x`.
    #[inline(always)]
    fn drift(&self, kind: usize, x: f64) -> f64 {
        match kind {
            0 => 0.1 * cbrt(sin(x)) + self.cos_2pi_t_sq + self.exp_neg_t,
            1 => 0.1 * sin(x) + self.cos_2pi_t,
            2 => -x * self.cos_t - sin(x) - cos(x),
            _ => sin(x) + cos(exp(-x * self.t)),
        }
    }
}

fn leader_velocity(t: f64, x: f64) -> f64 {
    let u0 = 2.0 * cos(0.1 * PI * t) / (1.0 + exp(-t));
    u0 * cos(t) + 0.2 * sin(x)
}

/// The swarm: the in-neighbour graph as CSR (rows in follower order), the pinning gains,
/// `d_i + b_i` and the initial states.
pub struct HandSwarm {
    start: Vec<usize>,
    col: Vec<u32>,
    wt: Vec<f64>,
    pin: Vec<f64>,
    weight: Vec<f64>,
    x0: Vec<f64>,
}

/// The end of a run: follower states, the leader's, the held controls, the events per
/// follower, and the seconds of the stepping (all of it, and the RK4 passes).
pub struct HandRun {
    pub x: Vec<f64>,
    pub u: Vec<f64>,
    pub x_leader: f64,
    pub events: Vec<u64>,
    pub seconds: f64,
    pub rk4_seconds: f64,
}

impl HandSwarm {
    /// `edges`: `(i, j, a_ij)` with followers numbered 1..N, `i` hearing `j`, in the order
    /// the sums run (etsmc's: sorted by `(i, j)`).
    pub fn new(edges: &[(u32, u32, f64)], pin: Vec<f64>, x0: Vec<f64>) -> HandSwarm {
        let n = x0.len();
        let mut start = vec![0usize; n + 1];
        for &(i, _, _) in edges {
            start[i as usize] += 1;
        }
        for i in 0..n {
            start[i + 1] += start[i];
        }
        let mut fill = start.clone();
        let mut col = vec![0u32; edges.len()];
        let mut wt = vec![0.0; edges.len()];
        for &(i, j, a) in edges {
            let p = &mut fill[i as usize - 1];
            col[*p] = j - 1;
            wt[*p] = a;
            *p += 1;
        }
        let weight = (0..n)
            .map(|i| wt[start[i]..start[i + 1]].iter().sum::<f64>() + pin[i])
            .collect();
        HandSwarm {
            start,
            col,
            wt,
            pin,
            weight,
            x0,
        }
    }

    /// `steps` steps of `dt` on `threads` threads.
    pub fn run(&self, steps: usize, dt: f64, threads: usize) -> HandRun {
        let n = self.x0.len();
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("thread pool");
        let mut x = self.x0.clone();
        let mut xl = 0.0f64;
        // The drifts at the last tick (the first RK4 stage of the next step).
        let mut fv = vec![0.0; n];
        let mut v0 = 0.0f64;
        let mut u = vec![0.0; n];
        let mut s_ref = vec![0.0; n];
        let mut events = vec![0u64; n];
        // Broadcasts (state, rate) before the first update: the initial states at rest.
        let mut published: Vec<[f64; 2]> = x.iter().map(|&v| [v, 0.0]).collect();
        let mut next = published.clone();

        let begin = Instant::now();
        let mut rk4_seconds = 0.0;
        pool.install(|| {
            for k in 0..=steps {
                let t = k as f64 * dt;
                if k > 0 {
                    let rk4 = Instant::now();
                    let t0 = (k - 1) as f64 * dt;
                    let h2 = 0.5 * dt;
                    let (b, c) = (Terms::at(t0 + h2), Terms::at(t));
                    x.par_chunks_mut(CHUNK)
                        .zip(u.par_chunks(CHUNK))
                        .zip(fv.par_chunks(CHUNK))
                        .enumerate()
                        .for_each(|(ci, ((xs, us), fs))| {
                            for (l, ((xi, &ui), &fi)) in xs.iter_mut().zip(us).zip(fs).enumerate() {
                                let kind = (ci * CHUNK + l) % 4;
                                let k1 = fi + ui;
                                let k2 = b.drift(kind, *xi + h2 * k1) + ui;
                                let k3 = b.drift(kind, *xi + h2 * k2) + ui;
                                let k4 = c.drift(kind, *xi + dt * k3) + ui;
                                *xi += dt / 6.0 * (k1 + 2.0 * (k2 + k3) + k4);
                            }
                        });
                    let l1 = v0;
                    let l2 = leader_velocity(t0 + h2, xl + h2 * l1);
                    let l3 = leader_velocity(t0 + h2, xl + h2 * l2);
                    let l4 = leader_velocity(t, xl + dt * l3);
                    xl += dt / 6.0 * (l1 + 2.0 * (l2 + l3) + l4);
                    rk4_seconds += rk4.elapsed().as_secs_f64();
                }
                let terms = Terms::at(t);
                v0 = leader_velocity(t, xl);
                let threshold = C0 + C1 * (-BETA * t).exp();
                let old = &published;
                let (x, start, col, wt, pin, weight) = (
                    &x,
                    &self.start,
                    &self.col,
                    &self.wt,
                    &self.pin,
                    &self.weight,
                );
                next.par_chunks_mut(CHUNK)
                    .zip(u.par_chunks_mut(CHUNK))
                    .zip(s_ref.par_chunks_mut(CHUNK))
                    .zip(events.par_chunks_mut(CHUNK))
                    .zip(fv.par_chunks_mut(CHUNK))
                    .enumerate()
                    .for_each(|(ci, ((((nx, us), sr), ev), fs))| {
                        for l in 0..nx.len() {
                            let i = ci * CHUNK + l;
                            // The neighbours first, then the leader (if pinned): etsmc's order.
                            let (mut rx, mut rv) = (0.0, 0.0);
                            for p in start[i]..start[i + 1] {
                                let [bx, bv] = old[col[p] as usize];
                                rx += wt[p] * bx;
                                rv += wt[p] * bv;
                            }
                            if pin[i] > 0.0 {
                                rx += pin[i] * xl;
                                rv += pin[i] * v0;
                            }
                            let f = terms.drift(i % 4, x[i]);
                            fs[l] = f;
                            let sigma = weight[i] * x[i] - rx;
                            let fired = k == 0 || {
                                let sigma_dot = weight[i] * (f + us[l]) - rv;
                                (G1 * (sr[l] - sigma) + G2 * sigma_dot * sigma_dot).abs()
                                    - threshold
                                    >= 0.0
                            };
                            nx[l] = old[i];
                            if fired {
                                sr[l] = sigma;
                                let r = K * sigma.abs().sqrt() * sigma.signum();
                                let r = if sigma == 0.0 { 0.0 } else { r };
                                us[l] = (rv - r) * (1.0 / weight[i]) - f;
                                nx[l] = [x[i], f + us[l]];
                                ev[l] += 1;
                            }
                        }
                    });
                std::mem::swap(&mut published, &mut next);
            }
        });
        let seconds = begin.elapsed().as_secs_f64();
        HandRun {
            x,
            u,
            x_leader: xl,
            events,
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
