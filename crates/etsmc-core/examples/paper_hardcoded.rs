//! The paper's example hard-coded (no expressions, no recording, no trait objects): the
//! practical speed limit that `benchmarks/run.py` compares the harness against.
//! Same semantics as the harness (README, Semantics): RK4 with held controls, the `paper`
//! law, `sinha2017` on the tracking-error level, simultaneous updates.
//!
//! `cargo run --release -p etsmc-core --features sim --example paper_hardcoded [t_end] [dt]`
//! prints `{"seconds": .., "steps": .., "events": .., "x_final": [..]}`.
use std::f64::consts::PI;
use std::time::Instant;

use etsmc_core::expr::math::{cbrt, cos, exp, pow, sin};

// The numbers only (no code) are shared with the harness.
use etsmc_core::sim::preset::constants::{BETA, C0, C1, G1, G2, K, TAU, X0};

const N: usize = 4;

#[inline(always)]
fn rates(t: f64, x: &[f64; N + 1], u: &[f64; N], out: &mut [f64; N + 1], f: &mut [f64; N + 1]) {
    // etsmc's elementary functions (SLEEF's 1-ULP kernels), as the expressions use them.
    let u0 = 2.0 * cos(0.1 * PI * t) / (1.0 + exp(-t));
    f[0] = u0 * cos(t) + 0.2 * sin(x[0]);
    f[1] = 0.1 * cbrt(sin(x[1])) + pow(cos(2.0 * PI * t), 2.0) + exp(-t);
    f[2] = 0.1 * sin(x[2]) + cos(2.0 * PI * t);
    f[3] = -x[3] * cos(t) - sin(x[3]) - cos(x[3]);
    f[4] = sin(x[4]) + cos(exp(-x[4] * t));
    out[0] = f[0];
    for i in 1..=N {
        out[i] = f[i] + u[i - 1];
    }
}

/// The end of a run: the steps, the states (leader first), the held controls, the events,
/// the shortest inter-event time and the seconds of the stepping.
pub struct PaperRun {
    pub steps: usize,
    pub x: [f64; N + 1],
    pub u: [f64; N],
    pub events: usize,
    pub min_iet: f64,
    pub seconds: f64,
}

/// The paper's example from `t = 0` to `t_end` in steps of `dt`.
pub fn run(t_end: f64, dt: f64) -> PaperRun {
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
    let start = Instant::now();
    let mut x = X0;
    let mut u = [0.0; N];
    let mut f = [0.0; N + 1];
    let mut xdot = [0.0; N + 1];
    let mut events = 0usize;
    let mut last_t = [0.0; N];
    let mut min_iet = f64::INFINITY;
    for step in 0..=steps {
        let t = step as f64 * dt;
        if step > 0 {
            let t0 = (step - 1) as f64 * dt;
            let h2 = 0.5 * dt;
            let (mut k1, mut k2, mut k3, mut k4, mut s, mut fs) = (
                [0.0; N + 1],
                [0.0; N + 1],
                [0.0; N + 1],
                [0.0; N + 1],
                [0.0; N + 1],
                [0.0; N + 1],
            );
            rates(t0, &x, &u, &mut k1, &mut fs);
            for q in 0..=N {
                s[q] = x[q] + h2 * k1[q];
            }
            rates(t0 + h2, &s, &u, &mut k2, &mut fs);
            for q in 0..=N {
                s[q] = x[q] + h2 * k2[q];
            }
            rates(t0 + h2, &s, &u, &mut k3, &mut fs);
            for q in 0..=N {
                s[q] = x[q] + dt * k3[q];
            }
            rates(t, &s, &u, &mut k4, &mut fs);
            for q in 0..=N {
                x[q] += dt / 6.0 * (k1[q] + 2.0 * (k2[q] + k3[q]) + k4[q]);
            }
        }
        rates(t, &x, &u, &mut xdot, &mut f);
        let mut e = [0.0; N];
        let mut fired = [step == 0; N];
        let thr = c0 + c1 * (-beta * t).exp();
        for i in 0..N {
            e[i] = x[i + 1] - x[0];
            let ed = xdot[i + 1] - xdot[0];
            if step > 0 {
                fired[i] = (g1 * e[i] + g2 * ed * ed).abs() - thr >= 0.0;
            }
        }
        if fired.iter().any(|&b| b) {
            let mut r = [0.0; N];
            for i in 0..N {
                let sigma: f64 = (0..N).map(|j| h[i][j] * e[j]).sum();
                r[i] = reach(sigma) + f[i + 1] - f[0];
            }
            let y = solve(&r);
            for i in 0..N {
                if fired[i] {
                    u[i] = -y[i];
                    if step > 0 {
                        min_iet = min_iet.min(t - last_t[i]);
                    }
                    last_t[i] = t;
                    events += 1;
                }
            }
        }
    }
    PaperRun {
        steps,
        x,
        u,
        events,
        min_iet,
        seconds: start.elapsed().as_secs_f64(),
    }
}

fn main() {
    let args: Vec<f64> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let t_end = args.first().copied().unwrap_or(10.0);
    let dt = args.get(1).copied().unwrap_or(1e-4);
    let PaperRun {
        steps,
        x,
        u: _,
        events,
        min_iet,
        seconds: secs,
    } = run(t_end, dt);
    println!(
        "{{\"seconds\": {secs}, \"steps\": {steps}, \"events\": {events}, \"min_iet\": {min_iet}, \"x_final\": [{}]}}",
        x.iter()
            .map(|v| format!("{v:.17e}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
}
