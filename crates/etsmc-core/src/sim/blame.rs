//! Which agent made a run's state non-finite (README, "Reliability"). Under a centralized
//! law every control uses every agent's drift (through `H^-1`), so one follower's NaN
//! reaches every follower within the step, and the first non-finite state in agent order
//! need not be the cause. Once a step failed (never before: nothing here runs on a healthy
//! step), each failed agent's own expressions are evaluated again from its state at the
//! start of the step, at the step's stage times: the first agent whose own drift or
//! disturbance is non-finite from finite inputs is the cause.

use std::string::String;
use std::vec;

use super::model::Model;

/// Which of an agent's expressions gave a non-finite value.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Part {
    /// Its dynamics (the leader's nominal velocity).
    Drift,
    /// Its disturbance.
    Disturbance,
}

/// An agent's own expression that gave `value` (not finite) at `t` from a finite state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Fault {
    pub part: Part,
    /// The state component of the expression (0 when m = 1).
    pub component: usize,
    pub t: f64,
    pub value: f64,
}

/// A non-finite state found by a step: the agent (or slot of a chunk), its value, and
/// the cause in that agent's own expressions when there is one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Bad {
    pub slot: usize,
    pub value: f64,
    pub fault: Option<Fault>,
}

impl Bad {
    /// The order in which findings are reported: an agent with a fault of its own first,
    /// then the lowest slot.
    pub(crate) fn key(&self) -> (bool, usize) {
        (self.fault.is_none(), self.slot)
    }

    /// The one of `a` and `b` reported first.
    pub(crate) fn first(a: Option<Bad>, b: Bad) -> Bad {
        match a {
            Some(a) if a.key() <= b.key() => a,
            _ => b,
        }
    }
}

fn non_finite(part: Part, t: f64, values: &[f64]) -> Option<Fault> {
    let c = values.iter().position(|v| !v.is_finite())?;
    Some(Fault {
        part,
        component: c,
        t,
        value: values[c],
    })
}

fn all_finite(values: &[f64]) -> bool {
    values.iter().all(|v| v.is_finite())
}

/// The step's start state of agent `agent` and what it was stepped with: its drift `f0`
/// and disturbance `d0` (`None`: undisturbed) at `t0`, its held control (`None`: the
/// leader).
pub(crate) struct Start<'a> {
    pub x0: &'a [f64],
    pub f0: &'a [f64],
    pub d0: Option<&'a [f64]>,
    pub u: Option<&'a [f64]>,
}

/// Agent `agent`'s RK4 step from `t0` to `t1` (the harness's stages, README, Semantics;
/// `mid`, `end`: the model's caches at `t0 + dt/2` and `t1`) done again, checked stage by
/// stage: the first of its own expressions that is not finite where its inputs (the time
/// and the stage state) are. `None` when every one is finite, or when the stage state or
/// the held control is not (the cause is elsewhere, e.g. another agent's NaN reaching
/// this one through the control). Cold: the kernels call it only for a state that is not
/// finite.
#[cold]
#[inline(never)]
pub(crate) fn own_fault(
    model: &dyn Model,
    agent: usize,
    dt: f64,
    (t0, t1): (f64, f64),
    (mid, end): (&[f64], &[f64]),
    s: Start<'_>,
) -> Option<Fault> {
    let m = s.x0.len();
    if !all_finite(s.x0) {
        return None;
    }
    let h2 = 0.5 * dt;
    let tm = t0 + h2;
    let mut dmid = vec![0.0; m];
    let mut dend = vec![0.0; m];
    if let Some(d0) = s.d0 {
        model.disturbance(agent, tm, mid, &mut dmid);
        model.disturbance(agent, t1, end, &mut dend);
        let found = non_finite(Part::Disturbance, t0, d0)
            .or_else(|| non_finite(Part::Disturbance, tm, &dmid))
            .or_else(|| non_finite(Part::Disturbance, t1, &dend));
        if found.is_some() {
            return found;
        }
    }
    if let Some(f) = non_finite(Part::Drift, t0, s.f0) {
        return Some(f);
    }
    let u = |c: usize| s.u.map_or(0.0, |u| u[c]);
    if s.u.is_some_and(|u| !all_finite(u)) {
        return None;
    }
    let d0 = |c: usize| s.d0.map_or(0.0, |d| d[c]);
    let mut k: vec::Vec<f64> = (0..m).map(|c| s.f0[c] + d0(c) + u(c)).collect();
    // Stages 2, 3, 4: (time, cache, the fraction of dt from x0, the stage's disturbance).
    let stages = [
        (tm, mid, h2, &dmid),
        (tm, mid, h2, &dmid),
        (t1, end, dt, &dend),
    ];
    let mut st = vec![0.0; m];
    let mut rate = vec![0.0; m];
    for (t, cache, h, d) in stages {
        for c in 0..m {
            st[c] = s.x0[c] + h * k[c];
        }
        if !all_finite(&st) {
            return None;
        }
        model.drift(agent, t, &st, cache, &mut rate);
        if let Some(f) = non_finite(Part::Drift, t, &rate) {
            return Some(f);
        }
        for c in 0..m {
            k[c] = rate[c] + d[c] + u(c);
        }
    }
    None
}

/// Agent `agent`'s own expressions at the single time `t` (the located runs: the start of
/// the step that could not be taken), from its finite state `x` there.
pub(crate) fn fault_at(model: &dyn Model, agent: usize, t: f64, x: &[f64]) -> Option<Fault> {
    if !all_finite(x) {
        return None;
    }
    let m = x.len();
    let mut cache = vec![0.0; model.cache_len()];
    model.prepare(t, &mut cache);
    let mut out = vec![0.0; m];
    if model.is_disturbed(agent) {
        model.disturbance(agent, t, &cache, &mut out);
        if let Some(f) = non_finite(Part::Disturbance, t, &out) {
            return Some(f);
        }
    }
    model.drift(agent, t, x, &cache, &mut out);
    non_finite(Part::Drift, t, &out)
}

/// What a failure's message says about agent `agent` (of state dimension `m`) after
/// `follower 2, `: its expression as given (and the definitions it uses), and, with
/// `fault`, what that expression gave; without one under a centralized law (`central`),
/// that the cause may be elsewhere.
pub(crate) fn about(
    model: &dyn Model,
    m: usize,
    agent: usize,
    fault: Option<&Fault>,
    central: bool,
) -> Option<String> {
    let Some(f) = fault else {
        let mut about = model.describe(agent)?;
        if central {
            // Every control of a centralized law uses every drift (H^-1 F).
            about.push_str(" (the first state to fail, and none of the failed agents' own expressions gave a non-finite value from a finite state: under a centralized law every control uses every agent's dynamics, so the cause may be another agent's)");
        }
        return Some(about);
    };
    let described = match f.part {
        Part::Drift => model.describe(agent),
        Part::Disturbance => model.describe_disturbance(agent),
    };
    let what = match f.part {
        Part::Drift => "its dynamics",
        Part::Disturbance => "its disturbance",
    };
    let mut about = described.unwrap_or_else(|| String::from(what));
    if m > 1 {
        about.push_str(&std::format!(" (component {})", f.component));
    }
    let from = match f.part {
        Part::Drift => " from a finite state",
        Part::Disturbance => "",
    };
    about.push_str(&std::format!(" gives {} at t = {}{from}", f.value, f.t));
    Some(about)
}
