//! The paper's example hard-coded (no expressions, no trait objects), written for SIMD
//! kernels: the practical speed limit that `benchmarks/run.py` compares the harness
//! against. Same semantics as the harness (README, Semantics): RK4 with held controls, the
//! `paper` law, `sinha2017` on the tracking-error level, simultaneous updates.
//!
//! etsmc's elementary functions are 4-wide SIMD kernels (SLEEF's 1-ULP ones), so the
//! program calls them on blocks (`etsmc_core::expr::math::*_each`, each value the bits of
//! the single-value function in any lane), five kernels a stage: `exp` on `-x_4 t`, `sin`
//! on the five `x_i` (two vectors), `cos` on `x_3` and `exp(-x_4 t)`, `cbrt` on
//! `sin(x_1)`, in that order (the calls that wait for another last: this order ran
//! fastest of eight, benchmarks/README.md). The time-only terms depend on `t` alone: the
//! next step's `cos(0.1 pi t)`, `cos t` and `e^-t` ride in the free lanes of this step's
//! `cos` and `exp` calls, and `cos(2 pi t)` is a block call over the stage times of
//! [`BLOCK`] steps (its square the product, as etsmc compiles `x ^ 2`). The
//! tick's drifts at `t` are the next step's first stage (the same arguments, so the same
//! bits, as etsmc does). The arithmetic is otherwise the harness's operation for
//! operation, so the run ends in the same bits (`tests/hand_paper.rs`).
//!
//! `cargo run --release -p etsmc-core --features sim --example paper_hardcoded [t_end] [dt]
//! [--record] [--repeat=N]` prints `{"seconds": .., "cpu_seconds": .., "steps": ..,
//! "events": .., "x_final": [..]}`;
//! `--record` also writes the rows of etsmc's full recording (the trajectory in the long
//! form, the event log) into preallocated columns, as the numba loop (g) does, and adds
//! `"rows"` and `"event_rows"`; `--repeat=N` prints the fastest of `N` runs in the process.
use std::f64::consts::PI;
use std::time::Instant;

use etsmc_core::expr::math::{cbrt, cos_each, exp_each, sin_each};

// The numbers only (no code) are shared with the harness.
use etsmc_core::sim::preset::constants::{BETA, C0, C1, G1, G2, K, TAU, X0};

const N: usize = 4;

/// Steps whose time-only terms are computed together (two stage times a step).
const BLOCK: usize = 128;

/// The time-only terms of the drifts at one time `t`.
#[derive(Clone, Copy, Default)]
struct Time {
    t: f64,
    /// The leader's `u0(t) cos t`, `u0 = 2 cos(0.1 pi t) / (1 + e^-t)`.
    lead: f64,
    cos_t: f64,
    /// `cos(2 pi t)`.
    c2: f64,
    /// `cos(2 pi t) ^ 2`: the product, as etsmc compiles `x ^ 2`.
    c2_sq: f64,
    /// `e^-t`.
    exp_neg: f64,
}

impl Time {
    /// The terms at `t` from `cos(0.1 pi t)`, `cos t`, `cos(2 pi t)`, its square and `e^-t`.
    #[inline(always)]
    fn new(t: f64, c01: f64, cos_t: f64, c2: f64, c2_sq: f64, exp_neg: f64) -> Time {
        let u0 = 2.0 * c01 / (1.0 + exp_neg);
        Time {
            t,
            lead: u0 * cos_t,
            cos_t,
            c2,
            c2_sq,
            exp_neg,
        }
    }
}

/// `c2 = cos(2 pi t)` (a block call) and `sq = c2 ^ 2` at every time of `ts`.
fn squares(ts: &[f64], c2: &mut [f64], sq: &mut [f64]) {
    let n = ts.len();
    for (c, &t) in c2.iter_mut().zip(ts) {
        *c = 2.0 * PI * t;
    }
    cos_each(&mut c2[..n]);
    for (s, &c) in sq[..n].iter_mut().zip(&c2[..n]) {
        *s = c * c;
    }
}

/// The `cos(0.1 pi t)`, `cos t` (`cos` on four lanes) and `e^-t` of two times, in the
/// lanes a step's stages leave free (`drifts`' spare lanes) or, before the first step,
/// in calls of their own.
#[derive(Clone, Copy, Default)]
struct Ahead {
    cos: [f64; 4],
    exp: [f64; 2],
}

/// The time-only terms of the two times `[th, te]` from the values of `ahead` and the
/// squares' block at `q` (the first time's index).
#[inline(always)]
fn stage_times(ts: [f64; 2], ahead: &Ahead, c2: &[f64], sq: &[f64], q: usize) -> (Time, Time) {
    let [c01h, cth, c01e, cte] = ahead.cos;
    (
        Time::new(ts[0], c01h, cth, c2[q], sq[q], ahead.exp[0]),
        Time::new(ts[1], c01e, cte, c2[q + 1], sq[q + 1], ahead.exp[1]),
    )
}

/// The drifts `f` of the five agents at the state `x` (leader first), without the
/// controls: five kernel calls (`exp` on `-x_4 t` and the two `spare_exp`, `sin` on the
/// five `x_i` in two vectors, `cos` on `x_3`, `exp(-x_4 t)` and the two `spare_cos`, and
/// `cbrt` of `sin(x_1)` alone, through the single-value function: a block's leftover
/// lane costs the same kernel and more around it), the spare lanes' values returned.
#[inline(always)]
fn drifts(
    tt: &Time,
    x: &[f64; N + 1],
    f: &mut [f64; N + 1],
    spare_cos: [f64; 2],
    spare_exp: [f64; 2],
) -> ([f64; 2], [f64; 2]) {
    let mut e4 = [-x[4] * tt.t, spare_exp[0], spare_exp[1], 0.0];
    exp_each(&mut e4);
    let mut s = *x;
    sin_each(&mut s);
    // Four lanes, one vector (a block's leftover lanes are one call each).
    let mut c = [x[3], e4[0], spare_cos[0], spare_cos[1]];
    cos_each(&mut c);
    let r1 = cbrt(s[1]);
    f[0] = tt.lead + 0.2 * s[0];
    f[1] = 0.1 * r1 + tt.c2_sq + tt.exp_neg;
    f[2] = 0.1 * s[2] + tt.c2;
    f[3] = -x[3] * tt.cos_t - s[3] - c[0];
    f[4] = s[4] + c[1];
    ([c[2], c[3]], [e4[1], e4[2]])
}

/// `k = f + u` (the leader has no control).
#[inline(always)]
fn with_controls(f: &[f64; N + 1], u: &[f64; N]) -> [f64; N + 1] {
    let mut k = *f;
    for i in 1..=N {
        k[i] += u[i - 1];
    }
    k
}

/// The rows of etsmc's full recording: the trajectory in the long form (agents 0..4 at
/// every grid time, NaN in the leader's `e`, `sigma`, `u`) and the event log (agent, its
/// event number, step, `t`, inter-event time, `|e|`, `g`, `u`).
#[derive(Default)]
pub struct Rows {
    pub t: Vec<f64>,
    pub agent: Vec<u32>,
    pub x: Vec<f64>,
    pub e: Vec<f64>,
    pub sigma: Vec<f64>,
    pub u: Vec<f64>,
    pub events: Vec<[f64; 8]>,
}

impl Rows {
    /// Empty, with room for the rows of `steps` steps (kept from an earlier run, as an
    /// allocator gives a freed block back).
    fn clear_for(&mut self, steps: usize) {
        let rows = (N + 1) * (steps + 1);
        for column in [
            &mut self.t,
            &mut self.x,
            &mut self.e,
            &mut self.sigma,
            &mut self.u,
        ] {
            column.clear();
            column.reserve(rows);
        }
        self.agent.clear();
        self.agent.reserve(rows);
        self.events.clear();
        self.events.reserve(N * (steps + 1));
    }
}

/// The end of a run: the steps, the states (leader first), the held controls, the events,
/// the shortest inter-event time, the seconds of the stepping and of them the seconds this
/// thread ran on a CPU (NaN where Linux's `schedstat` is not there; on a shared machine the
/// wall time also holds the other processes' turns).
pub struct PaperRun {
    pub steps: usize,
    pub x: [f64; N + 1],
    pub u: [f64; N],
    pub events: usize,
    pub min_iet: f64,
    pub seconds: f64,
    pub cpu_seconds: f64,
}

/// The seconds this thread has run on a CPU, from `/proc/thread-self/schedstat`.
fn on_cpu() -> f64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse::<f64>().ok())
        .map_or(f64::NAN, |ns| ns * 1e-9)
}

/// The paper's example from `t = 0` to `t_end` in steps of `dt`, not recorded.
pub fn run(t_end: f64, dt: f64) -> PaperRun {
    run_with::<false>(t_end, dt, &mut Rows::default())
}

/// The same, recording etsmc's rows into `rows` when `RECORD`.
pub fn run_with<const RECORD: bool>(t_end: f64, dt: f64, rows: &mut Rows) -> PaperRun {
    let steps = (t_end / dt).round() as usize;
    // H = L + B for A = [[0,0,1,0],[0,0,0,0],[0,1,0,0],[0,0,1,0]], B = diag(1,1,0,0):
    // rows: 1: 2e1 - e3, 2: e2, 3: e3 - e2, 4: e4 - e3 (H is unit triangular in the order 2,3,1,4).
    let h = [
        [2.0, 0.0, -1.0, 0.0],
        [0.0, 1.0, 0.0, 0.0],
        [0.0, -1.0, 1.0, 0.0],
        [0.0, 0.0, -1.0, 1.0],
    ];
    // H^-1 by hand: y = H^-1 r  <=>  y2 = r2, y3 = r3 + y2, y1 = (r1 + y3)/2, y4 = r4 + y3.
    let solve = |r: &[f64; N]| {
        let y2 = r[1];
        let y3 = r[2] + y2;
        [(r[0] + y3) / 2.0, y2, y3, r[3] + y3]
    };
    let (k, tau, g1, g2, c0, c1, beta) = (K, TAU, G1, G2, C0, C1, BETA);
    let reach = |s: f64| {
        if s == 0.0 {
            0.0
        } else {
            k * s.abs().powf(tau) * s.signum()
        }
    };
    let (start, cpu_start) = (Instant::now(), on_cpu());
    if RECORD {
        rows.clear_for(steps);
    }
    let mut x = X0;
    let mut u = [0.0; N];
    // The drifts at the last tick (the next step's first stage).
    let mut f = [0.0; N + 1];
    let mut events = 0usize;
    let mut counts = [0usize; N];
    let mut last_t = [0.0; N];
    let mut min_iet = f64::INFINITY;
    let h2 = 0.5 * dt;
    // The stage times of a block of steps, `t0 + dt/2` and `t` of each step in turn, and
    // their `cos(2 pi t)` and squares.
    let (mut ts, mut c2, mut sq) = ([0.0; 2 * BLOCK], [0.0; 2 * BLOCK], [0.0; 2 * BLOCK]);
    // The other terms of the step's two times, computed in the last step's spare lanes.
    let (th1, te1) = (h2, dt);
    let mut ahead = Ahead {
        cos: [0.1 * PI * th1, th1, 0.1 * PI * te1, te1],
        exp: [-th1, -te1],
    };
    cos_each(&mut ahead.cos);
    exp_each(&mut ahead.exp);
    for step in 0..=steps {
        let t = step as f64 * dt;
        let te = if step == 0 {
            let mut c = [0.1 * PI * t, t, 2.0 * PI * t, 0.0];
            let mut em = [-t];
            cos_each(&mut c);
            exp_each(&mut em);
            Time::new(t, c[0], c[1], c[2], c[2] * c[2], em[0])
        } else {
            let j = (step - 1) % BLOCK;
            if j == 0 {
                let n = BLOCK.min(steps + 1 - step);
                for q in 0..n {
                    let s = step + q;
                    ts[2 * q] = (s - 1) as f64 * dt + h2;
                    ts[2 * q + 1] = s as f64 * dt;
                }
                squares(&ts[..2 * n], &mut c2, &mut sq);
            }
            let (th, te) = stage_times([ts[2 * j], ts[2 * j + 1]], &ahead, &c2, &sq, 2 * j);
            // The next step's times, whose terms ride in this step's spare lanes.
            let (thn, ten) = (step as f64 * dt + h2, (step + 1) as f64 * dt);
            let mut fs = [0.0; N + 1];
            let k1 = with_controls(&f, &u);
            let mut s = [0.0; N + 1];
            for q in 0..=N {
                s[q] = x[q] + h2 * k1[q];
            }
            let (ca, ea) = drifts(&th, &s, &mut fs, [0.1 * PI * thn, thn], [-thn, -ten]);
            let k2 = with_controls(&fs, &u);
            for q in 0..=N {
                s[q] = x[q] + h2 * k2[q];
            }
            let (cb, _) = drifts(&th, &s, &mut fs, [0.1 * PI * ten, ten], [0.0; 2]);
            let k3 = with_controls(&fs, &u);
            for q in 0..=N {
                s[q] = x[q] + dt * k3[q];
            }
            drifts(&te, &s, &mut fs, [0.0; 2], [0.0; 2]);
            let k4 = with_controls(&fs, &u);
            for q in 0..=N {
                x[q] += dt / 6.0 * (k1[q] + 2.0 * (k2[q] + k3[q]) + k4[q]);
            }
            ahead = Ahead {
                cos: [ca[0], ca[1], cb[0], cb[1]],
                exp: ea,
            };
            te
        };
        drifts(&te, &x, &mut f, [0.0; 2], [0.0; 2]);
        let xdot = with_controls(&f, &u);
        let mut e = [0.0; N];
        let mut g = [0.0; N];
        let mut fired = [step == 0; N];
        let thr = c0 + c1 * (-beta * t).exp();
        for i in 0..N {
            e[i] = x[i + 1] - x[0];
            let ed = xdot[i + 1] - xdot[0];
            if step > 0 {
                g[i] = (g1 * e[i] + g2 * ed * ed).abs() - thr;
                fired[i] = g[i] >= 0.0;
            }
        }
        let sigma_of = |e: &[f64; N]| -> [f64; N] {
            let mut sigma = [0.0; N];
            for i in 0..N {
                sigma[i] = (0..N).map(|j| h[i][j] * e[j]).sum();
            }
            sigma
        };
        let mut sigma = [f64::NAN; N];
        if RECORD {
            sigma = sigma_of(&e);
        }
        if fired.iter().any(|&b| b) {
            if !RECORD {
                sigma = sigma_of(&e);
            }
            let mut r = [0.0; N];
            for i in 0..N {
                r[i] = reach(sigma[i]) + f[i + 1] - f[0];
            }
            let y = solve(&r);
            for i in 0..N {
                if fired[i] {
                    u[i] = -y[i];
                    let iet = t - last_t[i];
                    if step > 0 {
                        min_iet = min_iet.min(iet);
                    }
                    if RECORD {
                        let iet = if counts[i] > 0 { iet } else { f64::NAN };
                        rows.events.push([
                            (i + 1) as f64,
                            counts[i] as f64,
                            step as f64,
                            t,
                            iet,
                            e[i].abs(),
                            g[i],
                            u[i],
                        ]);
                    }
                    counts[i] += 1;
                    last_t[i] = t;
                    events += 1;
                }
            }
        }
        if RECORD {
            for (a, &xa) in x.iter().enumerate() {
                rows.t.push(t);
                rows.agent.push(a as u32);
                rows.x.push(xa);
            }
            rows.e.push(f64::NAN);
            rows.sigma.push(f64::NAN);
            rows.u.push(f64::NAN);
            rows.e.extend_from_slice(&e);
            rows.sigma.extend_from_slice(&sigma);
            rows.u.extend_from_slice(&u);
        }
    }
    PaperRun {
        steps,
        x,
        u,
        events,
        min_iet,
        seconds: start.elapsed().as_secs_f64(),
        cpu_seconds: on_cpu() - cpu_start,
    }
}

fn main() {
    let record = std::env::args().any(|a| a == "--record");
    let repeat: usize = std::env::args()
        .find_map(|a| {
            a.strip_prefix("--repeat=")
                .map(|n| n.parse().expect("--repeat=N"))
        })
        .unwrap_or(1);
    let args: Vec<f64> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let t_end = args.first().copied().unwrap_or(10.0);
    let dt = args.get(1).copied().unwrap_or(1e-4);
    // The best of `repeat` runs in this process, the rows' columns kept from one run to
    // the next (as run.py times etsmc and (g), whose later runs find the freed columns'
    // memory already mapped).
    let mut rows = Rows::default();
    let runs: Vec<PaperRun> = (0..repeat.max(1))
        .map(|_| {
            if record {
                run_with::<true>(t_end, dt, &mut rows)
            } else {
                run(t_end, dt)
            }
        })
        .collect();
    let cpu = runs.iter().map(|r| r.cpu_seconds).fold(f64::NAN, f64::min);
    let PaperRun {
        steps,
        x,
        u: _,
        events,
        min_iet,
        seconds: secs,
        cpu_seconds: _,
    } = runs
        .into_iter()
        .min_by(|a, b| a.seconds.total_cmp(&b.seconds))
        .expect("one run at least");
    let cpu = if cpu.is_nan() {
        "null".to_string()
    } else {
        cpu.to_string()
    };
    let recorded = if record {
        format!(
            ", \"rows\": {}, \"event_rows\": {}",
            rows.t.len(),
            rows.events.len()
        )
    } else {
        String::new()
    };
    println!(
        "{{\"seconds\": {secs}, \"cpu_seconds\": {cpu}, \"steps\": {steps}, \"events\": {events}, \"min_iet\": {min_iet}, \"x_final\": [{}]{recorded}}}",
        x.iter()
            .map(|v| format!("{v:.17e}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
}
