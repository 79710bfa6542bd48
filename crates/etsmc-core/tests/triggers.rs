//! Every trigger rule (docs/scenario.md, `[trigger]`) against short scripted signal
//! sequences.
//!
//! Ticks are `t_k = k * dt` (computed, never accumulated). Tick 0 is the initial
//! sample (`Trigger::init`); later ticks call `Trigger::step`, and the test, like an
//! agent, copies `s` into `s_ref` whenever the trigger fires. Every expected number
//! below is worked out by hand from the rule's formula; the arithmetic is in the
//! comments and in the literal expressions.

use core::f64::consts::LN_2;

use etsmc_core::{ConfigError, Decision, Reason, SignalKind, SignalMode, Trigger, TriggerParams};

const DT: f64 = 0.1;
/// With `beta = ln 2 / DT`, `exp(-beta t_k) = 2^-k`, so decaying thresholds are dyadic.
const BETA_HALVING: f64 = LN_2 / DT;
const TOL: f64 = 1e-12;

/// Drives a trigger over `script[k] = (s_k, sdot_k)` at `t_k = k * DT` and returns the
/// decisions (index = tick) and the trigger.
fn run<const M: usize>(
    params: TriggerParams<f64>,
    script: &[([f64; M], [f64; M])],
) -> (Vec<Decision<f64>>, Trigger<f64>) {
    let mut trigger = Trigger::new(params);
    let mut s_ref = script[0].0;
    let mut out = vec![trigger.init(0.0, &s_ref)];
    for (k, (s, sdot)) in script.iter().enumerate().skip(1) {
        let d = trigger.step(k as f64 * DT, s, sdot, &s_ref);
        if d.fired {
            s_ref = *s;
        }
        out.push(d);
    }
    (out, trigger)
}

/// Scalar script without derivative.
fn levels(s: &[f64]) -> Vec<([f64; 1], [f64; 1])> {
    s.iter().map(|&v| ([v], [0.0])).collect()
}

/// The ticks that fired, with their reasons.
fn events(ds: &[Decision<f64>]) -> Vec<(usize, Reason)> {
    ds.iter()
        .enumerate()
        .filter(|(_, d)| d.fired)
        .map(|(k, d)| (k, d.reason))
        .collect()
}

fn close(got: f64, want: f64, what: &str) {
    assert!(
        (got - want).abs() <= TOL * want.abs().max(1.0),
        "{what}: got {got}, want {want}"
    );
}

/// Checks `g`, the threshold and the signal of one decision.
fn check(d: &Decision<f64>, g: f64, threshold: f64, signal: f64, k: usize) {
    close(d.g, g, &format!("g at tick {k}"));
    close(d.threshold, threshold, &format!("threshold at tick {k}"));
    close(d.signal, signal, &format!("signal at tick {k}"));
    assert_eq!(
        d.fired,
        d.reason != Reason::None,
        "fired/reason at tick {k}"
    );
}

use Reason::{Heartbeat, Init, Trigger as Fired};

// ---------------------------------------------------------------- sinha2017

#[test]
fn sinha2017_level_scalar() {
    // g1 = 0.5, g2 = 0.25, c0 = 0.5, c1 = 1, beta = ln2/dt: threshold_k = 0.5 + 2^-k.
    let p = TriggerParams::sinha2017(0.5, 0.25, 0.5, 1.0, BETA_HALVING).unwrap();
    let script = [
        ([3.0], [0.0]),  // k0: init
        ([1.0], [1.0]),  // k1: |0.5*1 + 0.25*1| = 0.75 vs 0.5 + 1/2 = 1.0 -> g = -0.25
        ([-3.0], [1.0]), // k2: |0.5*(-3) + 0.25*1| = |-1.25| = 1.25 vs 0.75 -> g = 0.5, fires
        ([-1.0], [2.0]), // k3: |-0.5 + 0.25*4| = 0.5 vs 0.625 -> g = -0.125
        ([0.5], [-2.0]), // k4: |0.25 + 0.25*4| = 1.25 vs 0.5625 -> g = 0.6875, fires
        ([0.0], [0.0]),  // k5: 0 vs 0.5 + 1/32 = 0.53125 -> g = -0.53125
    ];
    let (ds, _) = run(p, &script);
    assert_eq!(events(&ds), vec![(0, Init), (2, Fired), (4, Fired)]);
    // Init carries the level and g = threshold = 0.
    check(&ds[0], 0.0, 0.0, 3.0, 0);
    check(&ds[1], 0.75 - 1.0, 1.0, 1.0, 1);
    check(&ds[2], 1.25 - 0.75, 0.75, 3.0, 2);
    check(&ds[3], 0.5 - 0.625, 0.625, 1.0, 3);
    check(&ds[4], 1.25 - 0.5625, 0.5625, 0.5, 4);
    check(&ds[5], -0.53125, 0.53125, 0.0, 5);
}

#[test]
fn sinha2017_gap_scalar() {
    // Same constants; the rule sees eps = s_ref - s (eps' = -s', same square).
    let p = TriggerParams::sinha2017(0.5, 0.25, 0.5, 1.0, BETA_HALVING)
        .unwrap()
        .with_signal(SignalKind::Tracking, SignalMode::Gap)
        .unwrap();
    let script = [
        ([1.0], [0.0]),  // k0: init, s_ref = 1; the gap is 0
        ([0.5], [0.0]),  // k1: eps = 0.5 -> |0.25| vs 1.0 -> g = -0.75
        ([-1.0], [1.0]), // k2: eps = 2 -> |1 + 0.25| = 1.25 vs 0.75 -> g = 0.5, fires; s_ref = -1
        ([-1.5], [0.0]), // k3: eps = 0.5 -> 0.25 vs 0.625 -> g = -0.375
        ([1.0], [0.0]),  // k4: eps = -2 -> |-1| = 1 vs 0.5625 -> g = 0.4375, fires
    ];
    let (ds, _) = run(p, &script);
    assert_eq!(events(&ds), vec![(0, Init), (2, Fired), (4, Fired)]);
    check(&ds[0], 0.0, 0.0, 0.0, 0);
    check(&ds[1], -0.75, 1.0, 0.5, 1);
    check(&ds[2], 0.5, 0.75, 2.0, 2);
    check(&ds[3], -0.375, 0.625, 0.5, 3);
    check(&ds[4], 0.4375, 0.5625, 2.0, 4);
}

#[test]
fn sinha2017_level_m2_euclidean_and_elementwise_square() {
    // g1 = 0.5, g2 = 0.25, c0 = 4.5, c1 = 0.25, beta = ln2/dt: threshold_k = 4.5 + 0.25 * 2^-k.
    let p = TriggerParams::sinha2017(0.5, 0.25, 4.5, 0.25, BETA_HALVING).unwrap();
    let script = [
        ([0.0, 0.0], [0.0, 0.0]),
        // k1: components 0.5*4 + 0.25*2^2 = 3 and 0.5*6 + 0.25*(-2)^2 = 4 (element-wise
        // square, so the sign of s' is lost) -> norm 5 vs 4.5 + 0.125 = 4.625 -> g = 0.375.
        // (The max norm, 4, would not fire; s'|s'| would give 3 and 2.)
        ([4.0, 6.0], [2.0, -2.0]),
        // k2: components 3 and -3 -> Euclidean sqrt(18) = 4.2426.. vs 4.5625 -> quiet.
        // (The 1-norm, 6, would fire.)
        ([6.0, -6.0], [0.0, 0.0]),
    ];
    let (ds, _) = run(p, &script);
    assert_eq!(events(&ds), vec![(0, Init), (1, Fired)]);
    // signal = |s| = sqrt(16 + 36) = sqrt(52), then sqrt(72)
    check(&ds[1], 5.0 - 4.625, 4.625, 52f64.sqrt(), 1);
    check(&ds[2], 18f64.sqrt() - 4.5625, 4.5625, 72f64.sqrt(), 2);
}

#[test]
fn sinha2017_gap_m2() {
    // g1 = 0.5, g2 = 0.25, c0 = 2, c1 = 1, beta = ln2/dt: threshold_k = 2 + 2^-k.
    let p = TriggerParams::sinha2017(0.5, 0.25, 2.0, 1.0, BETA_HALVING)
        .unwrap()
        .with_signal(SignalKind::Sigma, SignalMode::Gap)
        .unwrap();
    let script = [
        ([1.0, 1.0], [0.0, 0.0]), // init: s_ref = (1, 1)
        // k1: eps = (1-(-2), 1-5) = (3, -4), |eps| = 5; components 1.5 + 0.25*1 = 1.75 and
        // -2 + 0.25*4 = -1 -> sqrt(1.75^2 + 1) = sqrt(4.0625) vs 2.5 -> quiet
        ([-2.0, 5.0], [1.0, 2.0]),
        // k2: eps = (3, -4) again, s' = 0 -> (1.5, -2), norm 2.5 vs 2.25 -> g = 0.25, fires
        ([-2.0, 5.0], [0.0, 0.0]),
        // k3: s_ref = (-2, 5), eps = 0, s' = (2, 0) -> (1, 0), norm 1 vs 2.125 -> quiet
        ([-2.0, 5.0], [2.0, 0.0]),
    ];
    let (ds, _) = run(p, &script);
    assert_eq!(events(&ds), vec![(0, Init), (2, Fired)]);
    check(&ds[1], 4.0625f64.sqrt() - 2.5, 2.5, 5.0, 1);
    check(&ds[2], 2.5 - 2.25, 2.25, 5.0, 2);
    check(&ds[3], 1.0 - 2.125, 2.125, 0.0, 3);
}

// ---------------------------------------------------------------- periodic

#[test]
fn periodic_every_third_tick() {
    // h = 0.3 with dt = 0.1: t - t_last reaches 0.3 (within 1e-9 h) at k = 3, 6, 9.
    let p = TriggerParams::periodic(0.3).unwrap();
    let (ds, _) = run(p, &levels(&[1.0; 11]));
    assert_eq!(
        events(&ds),
        vec![(0, Init), (3, Fired), (6, Fired), (9, Fired)]
    );
    // g = (t - t_last) - h: k1: 0.1 - 0.3 = -0.2; k4: 0.4 - 0.3 (last event at 0.3) = -0.2.
    check(&ds[1], -0.2, 0.3, 1.0, 1);
    check(&ds[4], -0.2, 0.3, 1.0, 4);
    check(&ds[5], -0.1, 0.3, 1.0, 5);
}

#[test]
fn periodic_off_grid_period() {
    // h = 0.25 with dt = 0.1: the first tick past 0.25 is 0.3, then 0.6, 0.9 (elapsed 0.3).
    let p = TriggerParams::periodic(0.25).unwrap();
    let (ds, _) = run(p, &levels(&[1.0; 10]));
    assert_eq!(
        events(&ds),
        vec![(0, Init), (3, Fired), (6, Fired), (9, Fired)]
    );
    check(&ds[3], 0.3 - 0.25, 0.25, 1.0, 3);
}

#[test]
fn periodic_dt_fires_at_every_step_for_1e5_steps() {
    let h = 1e-4;
    let mut trigger = Trigger::new(TriggerParams::<f64>::periodic(h).unwrap());
    assert_eq!(trigger.init(0.0, &[0.0]).reason, Init);
    for k in 1..=100_000u32 {
        let t = f64::from(k) * h;
        let d = trigger.step(t, &[0.0], &[0.0], &[0.0]);
        assert!(d.fired, "periodic(dt) missed step {k} at t = {t}");
        assert_eq!(d.reason, Fired);
        // g = (t_k - t_{k-1}) - h is pure rounding, inside the slack 1e-9 h.
        assert!(d.g.abs() <= 1e-9 * h, "step {k}: g = {}", d.g);
    }
}

// ---------------------------------------------------------------- static

#[test]
fn static_level() {
    // fire when |s| - c0 >= 0, c0 = 1.
    let p = TriggerParams::static_threshold(1.0).unwrap();
    let (ds, _) = run(p, &levels(&[0.5, 0.5, -1.5, 1.0, 0.25]));
    // k1: 0.5 - 1 = -0.5; k2: 1.5 - 1 = 0.5 fires; k3: 1 - 1 = 0 fires (>= 0); k4: -0.75.
    assert_eq!(events(&ds), vec![(0, Init), (2, Fired), (3, Fired)]);
    check(&ds[1], -0.5, 1.0, 0.5, 1);
    check(&ds[2], 0.5, 1.0, 1.5, 2);
    check(&ds[3], 0.0, 1.0, 1.0, 3);
    check(&ds[4], -0.75, 1.0, 0.25, 4);
}

#[test]
fn static_gap() {
    // fire when |s_ref - s| >= c0 = 1.
    let p = TriggerParams::static_threshold(1.0)
        .unwrap()
        .with_signal(SignalKind::Tracking, SignalMode::Gap)
        .unwrap();
    let (ds, _) = run(p, &levels(&[0.0, 0.5, 1.25, 1.5, 0.0]));
    // k1: eps 0.5 -> -0.5; k2: eps 1.25 -> 0.25 fires, s_ref = 1.25;
    // k3: eps 0.25 -> -0.75 (the level 1.5 would have fired); k4: eps 1.25 -> 0.25 fires.
    assert_eq!(events(&ds), vec![(0, Init), (2, Fired), (4, Fired)]);
    check(&ds[1], -0.5, 1.0, 0.5, 1);
    check(&ds[2], 0.25, 1.0, 1.25, 2);
    check(&ds[3], -0.75, 1.0, 0.25, 3);
    check(&ds[4], 0.25, 1.0, 1.25, 4);
}

// ---------------------------------------------------------------- relative

#[test]
fn relative_gap() {
    // fire when |eps| - (delta |s| + c0) >= 0, delta = 0.5, c0 = 0.25.
    let p = TriggerParams::relative(0.5, 0.25).unwrap();
    let (ds, _) = run(p, &levels(&[2.0, 1.5, 1.0, 2.0, -1.0]));
    // k1: eps 0.5, thr 0.75 + 0.25 = 1 -> g = -0.5
    // k2: eps 1.0, thr 0.5 + 0.25 = 0.75 -> g = 0.25, fires; s_ref = 1
    // k3: eps 1.0, thr 1.0 + 0.25 = 1.25 -> g = -0.25
    // k4: eps 2.0, thr 0.5 + 0.25 = 0.75 -> g = 1.25, fires
    assert_eq!(events(&ds), vec![(0, Init), (2, Fired), (4, Fired)]);
    check(&ds[0], 0.0, 0.0, 0.0, 0);
    check(&ds[1], -0.5, 1.0, 0.5, 1);
    check(&ds[2], 0.25, 0.75, 1.0, 2);
    check(&ds[3], -0.25, 1.25, 1.0, 3);
    check(&ds[4], 1.25, 0.75, 2.0, 4);
}

// ---------------------------------------------------------------- decaying

#[test]
fn decaying_gap() {
    // fire when |eps| - (c0 + c1 exp(-beta t)) >= 0; c0 = 0.25, c1 = 1, beta = ln2/dt,
    // so the threshold is 0.25 + 2^-k: 0.75, 0.5, 0.375, 0.3125.
    let p = TriggerParams::decaying(0.25, 1.0, BETA_HALVING).unwrap();
    let (ds, _) = run(p, &levels(&[0.0, 0.5, 0.625, 0.375, 0.25]));
    // k1: eps 0.5 -> -0.25; k2: eps 0.625 -> 0.125 fires, s_ref = 0.625;
    // k3: eps 0.25 -> -0.125; k4: eps 0.375 -> 0.0625 fires.
    assert_eq!(events(&ds), vec![(0, Init), (2, Fired), (4, Fired)]);
    check(&ds[1], -0.25, 0.75, 0.5, 1);
    check(&ds[2], 0.125, 0.5, 0.625, 2);
    check(&ds[3], -0.125, 0.375, 0.25, 3);
    check(&ds[4], 0.0625, 0.3125, 0.375, 4);
}

// ---------------------------------------------------------------- dynamic

/// Independent reference of the dynamic trigger at arbitrary tick times: the exact
/// zero-order-hold solution of `eta' = -lambda eta + w` over `[t_{k-1}, t_k]` with `w`
/// held from tick k-1 (after its decision, so `eps = 0` if it fired).
/// Returns per tick `(eta_k, w_k = delta |s_k| - |eps_k| before the decision, |eps_k|, fired_k)`.
fn dynamic_reference(
    delta: f64,
    lambda: f64,
    theta: f64,
    eta0: f64,
    times: &[f64],
    s: &[f64],
) -> Vec<(f64, f64, f64, bool)> {
    let mut eta = eta0;
    let mut s_ref = s[0];
    let mut w_held = delta * s[0].abs(); // eps(0) = 0
    let mut out = vec![(eta, w_held, 0.0, true)];
    for k in 1..times.len() {
        let h = times[k] - times[k - 1];
        let decay = (-lambda * h).exp();
        eta = decay * eta + (1.0 - decay) / lambda * w_held;
        let eps = (s_ref - s[k]).abs();
        let w = delta * s[k].abs() - eps;
        let fired = eta + theta * w <= 0.0;
        if fired {
            s_ref = s[k];
            w_held = delta * s[k].abs();
        } else {
            w_held = w;
        }
        out.push((eta, w, eps, fired));
    }
    out
}

#[test]
fn dynamic_hand_sequence() {
    // delta = 0.5, lambda = 2, theta = 1, eta0 = 0; dt = 0.1, so with a = e^-0.2 and
    // b = (1 - e^-0.2)/2 = 0.0906346..:
    //   k0: init, s = 1, held w = 0.5*1 = 0.5
    //   k1: eta = b*0.5 = 0.045317; s = 1, eps 0, w = 0.5 -> eta + w > 0, quiet
    //   k2: eta = a*0.045317 + b*0.5 = 0.082420; s = 0.2, eps 0.8, w = 0.1 - 0.8 = -0.7
    //       -> -0.6176 <= 0 fires; held w = 0.5*0.2 = 0.1 (eps = 0 after the event)
    //   k3: eta = a*0.082420 + b*0.1 = 0.076543; s = 0.3, eps 0.1, w = 0.05 -> quiet
    //   k4: eta = a*0.076543 + b*0.05 = 0.067200; s = 0, eps 0.2, w = -0.2 -> fires; held 0
    //   k5: eta = a*0.067200 = 0.055018; s = 0.05, eps 0.05, w = -0.025 -> 0.030 > 0 quiet
    //       (a static rule with the same w would fire here: eta is the budget)
    //   k6: eta = a*0.055018 + b*(-0.025) = 0.042779; s = 0.1, eps 0.1, w = -0.05 -> fires
    let (delta, lambda, theta) = (0.5, 2.0, 1.0);
    let s = [1.0, 1.0, 0.2, 0.3, 0.0, 0.05, 0.1];
    let p = TriggerParams::dynamic(delta, lambda, theta, 0.0).unwrap();
    let (ds, _) = run(p, &levels(&s));
    assert_eq!(
        events(&ds),
        vec![(0, Init), (2, Fired), (4, Fired), (6, Fired)]
    );
    let a = (-0.2f64).exp();
    let b = (1.0 - a) / 2.0;
    let eta1 = b * 0.5;
    let eta2 = a * eta1 + b * 0.5;
    let eta3 = a * eta2 + b * 0.1; // held w after the event at k2 is delta|s2| = 0.1, not -0.7
    // g = -(eta + theta w), threshold = eta, signal = |eps|
    check(&ds[1], -(eta1 + 0.5), eta1, 0.0, 1);
    check(&ds[2], -(eta2 - 0.7), eta2, 0.8, 2);
    check(&ds[3], -(eta3 + 0.05), eta3, 0.1, 3);
    assert!((eta1 - 0.045_317_3).abs() < 1e-6, "the comment's eta1");

    // The whole sequence against the reference loop.
    let times: Vec<f64> = (0..s.len()).map(|k| k as f64 * DT).collect();
    let want = dynamic_reference(delta, lambda, theta, 0.0, &times, &s);
    for (k, (d, &(eta, w, eps, fired))) in ds.iter().zip(&want).enumerate().skip(1) {
        assert_eq!(d.fired, fired, "tick {k}");
        check(d, -(eta + theta * w), eta, eps, k);
    }
}

#[test]
fn dynamic_eta_follows_exact_zoh_update_on_irregular_ticks() {
    // A longer, irregularly sampled run with eta0 > 0 and m = 1; eta from `Trigger::eta()`
    // after each tick must equal the reference loop.
    let (delta, lambda, theta, eta0) = (0.3, 1.5, 2.0, 0.05);
    let n = 200;
    let times: Vec<f64> = (0..n)
        .map(|k| {
            let k = k as f64;
            0.01 * k + 0.004 * (k * 0.7).sin().abs()
        })
        .collect();
    let s: Vec<f64> = times
        .iter()
        .map(|&t| (-0.5 * t).exp() * (3.0 * t).cos() + 0.2 * (11.0 * t).sin())
        .collect();
    let want = dynamic_reference(delta, lambda, theta, eta0, &times, &s);

    let mut trigger =
        Trigger::new(TriggerParams::<f64>::dynamic(delta, lambda, theta, eta0).unwrap());
    trigger.init(times[0], &[s[0]]);
    close(trigger.eta(), eta0, "eta after init");
    let mut s_ref = [s[0]];
    let mut fired_count = 0;
    for k in 1..n {
        let d = trigger.step(times[k], &[s[k]], &[0.0], &s_ref);
        let (eta, w, eps, fired) = want[k];
        assert_eq!(d.fired, fired, "tick {k}");
        close(trigger.eta(), eta, &format!("eta at tick {k}"));
        check(&d, -(eta + theta * w), eta, eps, k);
        if d.fired {
            assert_eq!(d.reason, Fired);
            s_ref = [s[k]];
            fired_count += 1;
        }
    }
    // The script is chosen so that the rule both fires and stays quiet.
    assert!(
        fired_count > 3 && fired_count < n - 10,
        "fired {fired_count}"
    );
}

// ---------------------------------------------------------------- dwell and heartbeat

#[test]
fn min_interval_suppresses_until_the_dwell_has_passed() {
    // static c0 = 1 on a level of 2: the rule fires at every tick; a dwell of 0.3 lets it
    // through at t = 0.3, 0.6, 0.9 (t9 - t6 = 0.29999999999999993, inside the 1e-9 slack).
    let p = TriggerParams::static_threshold(1.0)
        .unwrap()
        .with_min_interval(0.3)
        .unwrap();
    let (ds, _) = run(p, &levels(&[2.0; 11]));
    assert_eq!(
        events(&ds),
        vec![(0, Init), (3, Fired), (6, Fired), (9, Fired)]
    );
    // Suppressed ticks still report the rule's g (= 2 - 1 = 1 >= 0).
    check(&ds[1], 1.0, 1.0, 2.0, 1);
    assert_eq!(ds[1].reason, Reason::None);
}

#[test]
fn min_interval_lets_a_later_rule_event_through() {
    // Dwell 0.25; the rule (|s| >= 1) holds only at k1 (suppressed: 0.1 < 0.25) and k4.
    let p = TriggerParams::static_threshold(1.0)
        .unwrap()
        .with_min_interval(0.25)
        .unwrap();
    let (ds, _) = run(p, &levels(&[0.0, 2.0, 0.0, 0.0, 2.0, 2.0, 2.0, 2.0]));
    // k4 fires (0.4 >= 0.25), then the dwell runs from 0.4: k5, k6 suppressed, k7 (0.3) fires.
    assert_eq!(events(&ds), vec![(0, Init), (4, Fired), (7, Fired)]);
}

#[test]
fn max_interval_forces_a_heartbeat_when_quiet() {
    // static c0 = 10 never fires on |s| = 1; heartbeat every 0.4 -> k = 4, 8.
    let p = TriggerParams::static_threshold(10.0)
        .unwrap()
        .with_max_interval(0.4)
        .unwrap();
    let (ds, _) = run(p, &levels(&[1.0; 10]));
    assert_eq!(events(&ds), vec![(0, Init), (4, Heartbeat), (8, Heartbeat)]);
    // A heartbeat still reports the rule's (negative) g: 1 - 10 = -9.
    check(&ds[4], -9.0, 10.0, 1.0, 4);
}

#[test]
fn max_interval_on_a_quiet_gap_rule_resets_the_gap() {
    // relative(0, 0.5): fire when |eps| >= 0.5; the signal drifts by 0.125 per tick.
    // Heartbeat 0.3: k3 heartbeat (eps 0.375), then eps counts from s(k3) again.
    let p = TriggerParams::relative(0.0, 0.5)
        .unwrap()
        .with_max_interval(0.3)
        .unwrap();
    let s: Vec<f64> = (0..10).map(|k| 0.125 * k as f64).collect();
    let (ds, _) = run(p, &levels(&s));
    assert_eq!(
        events(&ds),
        vec![(0, Init), (3, Heartbeat), (6, Heartbeat), (9, Heartbeat)]
    );
    check(&ds[3], 0.375 - 0.5, 0.5, 0.375, 3);
    check(&ds[4], 0.125 - 0.5, 0.5, 0.125, 4);
}

#[test]
fn rule_and_heartbeat_together_is_a_trigger() {
    // The rule fires at k2 and the heartbeat (0.2) is also due there: reason Trigger.
    // Dwell 0.2 = heartbeat 0.2: whenever the heartbeat is due the dwell has passed.
    let p = TriggerParams::static_threshold(1.0)
        .unwrap()
        .with_min_interval(0.2)
        .unwrap()
        .with_max_interval(0.2)
        .unwrap();
    let (ds, _) = run(p, &levels(&[0.0, 2.0, 2.0, 0.0, 0.0, 2.0, 0.0, 0.0]));
    // k1: rule but dwell 0.1 < 0.2 -> none; k2: rule + both due -> Trigger;
    // k4: quiet, 0.2 since k2 -> Heartbeat; k5 rule, dwell 0.1 -> none;
    // k6: quiet, 0.2 since k4 -> Heartbeat.
    assert_eq!(
        events(&ds),
        vec![(0, Init), (2, Fired), (4, Heartbeat), (6, Heartbeat)]
    );
    assert_eq!(ds[1].reason, Reason::None);
    assert_eq!(ds[5].reason, Reason::None);
}

// ---------------------------------------------------------------- f32

#[test]
fn sinha2017_level_f32() {
    // The k2 tick of `sinha2017_level_scalar` in f32: g = 1.25 - 0.75 = 0.5.
    let p = TriggerParams::<f32>::sinha2017(0.5, 0.25, 0.5, 1.0, BETA_HALVING as f32).unwrap();
    let mut trig = Trigger::new(p);
    trig.init(0.0, &[3.0]);
    let d1 = trig.step(0.1, &[1.0], &[1.0], &[3.0]);
    assert!(!d1.fired);
    let d2 = trig.step(0.2, &[-3.0], &[1.0], &[3.0]);
    assert!(d2.fired);
    assert!((d2.g - 0.5).abs() < 1e-6);
    assert!((d2.threshold - 0.75).abs() < 1e-6);
}

// ---------------------------------------------------------------- validation

fn field<T: core::fmt::Debug>(r: Result<T, ConfigError>) -> &'static str {
    r.unwrap_err().field()
}

type P = TriggerParams<f64>;

#[test]
fn validation_errors_name_the_field() {
    let nan = f64::NAN;
    let inf = f64::INFINITY;
    // sinha2017(g1, g2, c0, c1, beta)
    assert_eq!(field(P::sinha2017(0.0, 1.0, 0.1, 0.1, 1.0)), "g1");
    assert_eq!(field(P::sinha2017(-1.0, 1.0, 0.1, 0.1, 1.0)), "g1");
    assert_eq!(field(P::sinha2017(1.0, 0.0, 0.1, 0.1, 1.0)), "g2");
    assert_eq!(field(P::sinha2017(1.0, 1.0, -0.1, 0.1, 1.0)), "c0");
    assert_eq!(field(P::sinha2017(1.0, 1.0, 0.1, -0.1, 1.0)), "c1");
    assert_eq!(field(P::sinha2017(1.0, 1.0, 0.0, 0.0, 1.0)), "c1");
    assert!(matches!(
        P::sinha2017(1.0, 1.0, 0.0, 0.0, 1.0),
        Err(ConfigError::Inconsistent { .. })
    ));
    assert_eq!(field(P::sinha2017(1.0, 1.0, 0.1, 0.1, 0.0)), "beta");
    assert_eq!(field(P::sinha2017(1.0, 1.0, 0.1, 0.1, -1.0)), "beta");
    assert_eq!(field(P::sinha2017(nan, 1.0, 0.1, 0.1, 1.0)), "g1");
    assert!(matches!(
        P::sinha2017(nan, 1.0, 0.1, 0.1, 1.0),
        Err(ConfigError::NotFinite { .. })
    ));
    assert_eq!(field(P::sinha2017(1.0, inf, 0.1, 0.1, 1.0)), "g2");
    assert_eq!(field(P::sinha2017(1.0, 1.0, nan, 0.1, 1.0)), "c0");
    assert_eq!(field(P::sinha2017(1.0, 1.0, 0.1, 0.1, nan)), "beta");
    // periodic(h)
    assert_eq!(field(P::periodic(0.0)), "h");
    assert_eq!(field(P::periodic(-1e-3)), "h");
    assert_eq!(field(P::periodic(nan)), "h");
    assert_eq!(field(P::periodic(inf)), "h");
    // static(c0)
    assert_eq!(field(P::static_threshold(-1.0)), "c0");
    assert_eq!(field(P::static_threshold(nan)), "c0");
    // relative(delta, c0)
    assert_eq!(field(P::relative(-0.1, 0.0)), "delta");
    assert_eq!(field(P::relative(0.1, -1.0)), "c0");
    assert_eq!(field(P::relative(nan, 0.0)), "delta");
    // decaying(c0, c1, beta)
    assert_eq!(field(P::decaying(-1.0, 1.0, 1.0)), "c0");
    assert_eq!(field(P::decaying(0.0, 0.0, 1.0)), "c1");
    assert_eq!(field(P::decaying(0.1, 0.1, 0.0)), "beta");
    assert_eq!(field(P::decaying(0.1, nan, 1.0)), "c1");
    // dynamic(delta, lambda, theta, eta0)
    assert_eq!(field(P::dynamic(0.0, 1.0, 1.0, 0.0)), "delta");
    assert_eq!(field(P::dynamic(0.5, 0.0, 1.0, 0.0)), "lambda");
    assert_eq!(field(P::dynamic(0.5, 1.0, -1.0, 0.0)), "theta");
    assert_eq!(field(P::dynamic(0.5, 1.0, 1.0, -1.0)), "eta0");
    assert_eq!(field(P::dynamic(0.5, nan, 1.0, 0.0)), "lambda");
}

#[test]
fn level_mode_is_rejected_on_gap_rules() {
    let level = |p: P| p.with_signal(SignalKind::Sigma, SignalMode::Level);
    assert_eq!(field(level(P::relative(0.5, 0.1).unwrap())), "mode");
    assert_eq!(field(level(P::decaying(0.1, 0.1, 1.0).unwrap())), "mode");
    assert_eq!(
        field(level(P::dynamic(0.5, 1.0, 1.0, 0.0).unwrap())),
        "mode"
    );
    // Gap rules default to the gap; level rules default to the level and accept both.
    assert_eq!(P::relative(0.5, 0.1).unwrap().mode(), SignalMode::Gap);
    assert_eq!(P::static_threshold(1.0).unwrap().mode(), SignalMode::Level);
    assert!(level(P::static_threshold(1.0).unwrap()).is_ok());
    assert!(level(P::periodic(1.0).unwrap()).is_ok());
    assert!(level(P::sinha2017(1.0, 1.0, 0.1, 0.1, 1.0).unwrap()).is_ok());
}

#[test]
fn interval_options_are_validated() {
    let base = || P::static_threshold(1.0).unwrap();
    // min_interval > max_interval, in either order of the builder calls
    let r = base()
        .with_max_interval(1.0)
        .unwrap()
        .with_min_interval(2.0);
    assert_eq!(field(r), "min_interval");
    let r = base()
        .with_min_interval(2.0)
        .unwrap()
        .with_max_interval(1.0);
    assert_eq!(field(r), "max_interval");
    // negative, NaN or -inf max_interval
    assert!(matches!(
        base().with_max_interval(-1.0),
        Err(ConfigError::OutOfRange {
            field: "max_interval",
            ..
        })
    ));
    assert_eq!(field(base().with_max_interval(f64::NAN)), "max_interval");
    assert_eq!(
        field(base().with_max_interval(f64::NEG_INFINITY)),
        "max_interval"
    );
    // negative or non-finite min_interval
    assert_eq!(field(base().with_min_interval(-0.1)), "min_interval");
    assert_eq!(field(base().with_min_interval(f64::NAN)), "min_interval");
    assert_eq!(
        field(base().with_min_interval(f64::INFINITY)),
        "min_interval"
    );
    // allowed: +inf heartbeat (the default), equal dwell and heartbeat, zero dwell
    assert!(base().with_max_interval(f64::INFINITY).is_ok());
    assert!(
        base()
            .with_min_interval(0.5)
            .unwrap()
            .with_max_interval(0.5)
            .is_ok()
    );
    assert!(base().with_min_interval(0.0).is_ok());
}

#[test]
fn a_shared_time_threshold_gives_the_same_decisions() {
    // A harness computes `time_threshold(t)` once per tick for all agents with the same
    // parameters and calls `step_with`; that must be `step`, bit for bit, for every rule.
    let rules = [
        TriggerParams::sinha2017(0.8, 0.05, 1e-3, 0.2, 1.0).unwrap(),
        TriggerParams::decaying(1e-3, 0.5, 2.0).unwrap(),
        TriggerParams::static_threshold(0.05).unwrap(),
        TriggerParams::relative(0.3, 1e-3).unwrap(),
        TriggerParams::dynamic(0.3, 2.0, 1.0, 0.1).unwrap(),
        TriggerParams::periodic(3e-3).unwrap(),
    ];
    for params in rules {
        let mut whole = Trigger::new(params);
        let (p, mut apart) = (params, etsmc_core::TriggerState::new(&params));
        let s0 = [0.7];
        assert_eq!(whole.init(0.0, &s0), apart.init(&p, 0.0, &s0));
        let mut s_ref = s0;
        for k in 1..2000 {
            let t = k as f64 * 1e-3;
            let s = [0.7 * (-t).exp() * (40.0 * t).cos()];
            let sdot = [-0.7 * (-t).exp() * ((40.0 * t).cos() + 40.0 * (40.0 * t).sin())];
            let a = whole.step(t, &s, &sdot, &s_ref);
            let b = apart.step_with(&p, p.time_threshold(t), t, &s, &sdot, &s_ref);
            assert_eq!(a.fired, b.fired, "{:?} at t = {t}", p.rule());
            assert_eq!(
                (a.g.to_bits(), a.threshold.to_bits()),
                (b.g.to_bits(), b.threshold.to_bits())
            );
            if a.fired {
                s_ref = s;
            }
        }
    }
}
