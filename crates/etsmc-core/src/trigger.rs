//! The per-agent trigger state machine (README, Semantics).
//!
//! A [`Trigger`] is evaluated once per tick on the agent's signal `s`, its time
//! derivative `s'` and the value `s_ref` the signal had at the agent's last event.
//! Its [`Decision`] carries everything a log needs: whether it fired and why, the
//! signal the rule saw, the trigger function `g` (the rule fires when `g >= 0`) and
//! the threshold inside `g`.

use crate::real::{Real, elapsed_reached, norm};
use crate::rule::{Rule, SignalMode, TriggerParams};

/// Why a trigger fired.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Reason {
    /// It did not fire.
    None,
    /// The first sample at `t = 0`.
    Init,
    /// The rule fired past the dwell time.
    Trigger,
    /// The heartbeat (`max_interval`) forced it.
    Heartbeat,
    /// Located events only: the first event of a follower after Zeno behaviour was
    /// regularized (`on_zeno = "regularize"` gave it a dwell time).
    Zeno,
}

impl Reason {
    /// The name used in event logs (`init`, `trigger`, `heartbeat`; `none` if not fired).
    pub fn as_str(&self) -> &'static str {
        match self {
            Reason::None => "none",
            Reason::Init => "init",
            Reason::Trigger => "trigger",
            Reason::Heartbeat => "heartbeat",
            Reason::Zeno => "zeno",
        }
    }

    /// The code of the event log's `reason` column: 0 init, 1 trigger, 2 heartbeat,
    /// 3 zeno (the order of the frame's categories); [`Reason::None`], never logged, is
    /// 255.
    pub fn code(self) -> u8 {
        match self {
            Reason::Init => 0,
            Reason::Trigger => 1,
            Reason::Heartbeat => 2,
            Reason::Zeno => 3,
            Reason::None => u8::MAX,
        }
    }

    /// The reason of [`TriggerParams::fires`]'s flags: whether the rule fired past the
    /// dwell time, whether the heartbeat is due.
    #[inline(always)]
    pub(crate) fn of_flags((rule, heartbeat): (bool, bool)) -> Reason {
        match (rule, heartbeat) {
            (true, _) => Reason::Trigger,
            (false, true) => Reason::Heartbeat,
            (false, false) => Reason::None,
        }
    }

    /// The reason of a [`Reason::code`] (`None` for any other value).
    pub fn from_code(code: u8) -> Reason {
        match code {
            0 => Reason::Init,
            1 => Reason::Trigger,
            2 => Reason::Heartbeat,
            3 => Reason::Zeno,
            _ => Reason::None,
        }
    }
}

/// The outcome of one trigger evaluation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Decision<T> {
    /// `true` when the agent samples (updates its control and broadcasts) now.
    pub fired: bool,
    /// Why (or [`Reason::None`]).
    pub reason: Reason,
    /// Euclidean norm of the signal the rule saw: the level `|s|` for level rules,
    /// the gap `|eps|` for gap rules.
    pub signal: T,
    /// The trigger function: the rule fires when `g >= 0` (eq. 27's `g` for `sinha2017`).
    pub g: T,
    /// The threshold term inside `g` (`c0 + c1 exp(-beta t)` for `sinha2017`).
    pub threshold: T,
}

impl<T: Real> Decision<T> {
    /// No event, nothing seen: what a follower's decision holds before its first tick.
    pub fn none() -> Self {
        Decision {
            fired: false,
            reason: Reason::None,
            signal: T::zero(),
            g: T::zero(),
            threshold: T::zero(),
        }
    }
}

/// How long it has been, at one tick, as [`TriggerState::step_clocked`] takes it from a
/// caller with a clock of its own; [`TriggerState::step_with`] derives it from `t`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Elapsed<T> {
    /// Time since the last event (the periodic rule's `g` is this less its period).
    pub since_event: T,
    /// Time since the previous tick (the dynamic rule's internal variable advances by it).
    pub since_tick: T,
    /// The periodic rule's period has passed (read by the periodic rule only).
    pub period: bool,
    /// The dwell time (`min_interval`) has passed.
    pub dwell: bool,
    /// The heartbeat (`max_interval`) is due.
    pub heartbeat: bool,
}

/// One agent's trigger: validated parameters plus the state between ticks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Trigger<T> {
    params: TriggerParams<T>,
    state: TriggerState<T>,
}

impl<T: Real> Trigger<T> {
    /// A trigger that has not sampled yet; call [`Trigger::init`] at the start time.
    pub fn new(params: TriggerParams<T>) -> Self {
        Self {
            state: TriggerState::new(&params),
            params,
        }
    }

    /// The parameters.
    pub fn params(&self) -> &TriggerParams<T> {
        &self.params
    }

    /// Time of the last event.
    pub fn last_event(&self) -> T {
        self.state.t_last
    }

    /// The dynamic trigger's internal variable at the last tick (0 for other rules).
    pub fn eta(&self) -> T {
        self.state.eta
    }

    /// The parameters and the state, apart (what [`crate::local_tick`] takes).
    pub fn split(&mut self) -> (&TriggerParams<T>, &mut TriggerState<T>) {
        (&self.params, &mut self.state)
    }

    /// The first sample at `t0` (reason `init`); `s` is the level there (the gap is 0).
    pub fn init(&mut self, t0: T, s: &[T]) -> Decision<T> {
        self.state.init(&self.params, t0, s)
    }

    /// Evaluates the rule at tick `t` and records an event if it fires.
    ///
    /// `s` and `sdot` are the signal level and its derivative now, `s_ref` the level at
    /// the last event (the caller keeps it and copies `s` into it when this fires).
    /// All three have the agent's state dimension. Infallible and allocation-free.
    #[inline]
    pub fn step(&mut self, t: T, s: &[T], sdot: &[T], s_ref: &[T]) -> Decision<T> {
        self.state.step(&self.params, t, s, sdot, s_ref)
    }
}

/// The state of a trigger between ticks, without its parameters: a harness running
/// many agents with one set of parameters keeps one of these per agent (32 bytes for
/// `f64`) and the parameters once. [`Trigger`] is the two together.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TriggerState<T> {
    t_last: T,
    /// Internal variable of the dynamic trigger, at `t_prev`.
    eta: T,
    /// Time of the previous tick.
    t_prev: T,
    /// `delta |s| - |eps|` after the previous tick's decision (held until this tick).
    w_prev: T,
}

impl<T: Real> TriggerState<T> {
    /// The state of a trigger with `params` that has not sampled yet.
    pub fn new(params: &TriggerParams<T>) -> Self {
        let eta = match params.rule {
            Rule::Dynamic { eta0, .. } => eta0,
            _ => T::zero(),
        };
        Self {
            t_last: T::zero(),
            eta,
            t_prev: T::zero(),
            w_prev: T::zero(),
        }
    }

    /// Time of the last event.
    pub fn last_event(&self) -> T {
        self.t_last
    }

    /// What [`TriggerState::step_clocked`] keeps of a tick at `t` under a rule other than
    /// the dynamic one (whose internal variable this leaves alone): the tick's time and,
    /// when it `fired`, the event's. For a harness that evaluates the rule itself on
    /// many agents at once, with the same formulas.
    #[cfg(feature = "sim")]
    #[inline(always)]
    pub(crate) fn ticked(&mut self, t: T, fired: bool) {
        self.t_prev = t;
        if fired {
            self.t_last = t;
        }
    }

    /// [`Trigger::init`] with the parameters given.
    pub fn init(&mut self, params: &TriggerParams<T>, t0: T, s: &[T]) -> Decision<T> {
        self.t_last = t0;
        self.t_prev = t0;
        self.eta = match params.rule {
            Rule::Dynamic { eta0, .. } => eta0,
            _ => T::zero(),
        };
        let level = norm(s);
        self.w_prev = match params.rule {
            Rule::Dynamic { delta, .. } => delta * level,
            _ => T::zero(),
        };
        let signal = match params.mode {
            SignalMode::Level => level,
            SignalMode::Gap => T::zero(),
        };
        Decision {
            fired: true,
            reason: Reason::Init,
            signal,
            g: T::zero(),
            threshold: T::zero(),
        }
    }

    /// [`Trigger::step`] with the parameters given (always the same ones for one state).
    #[inline]
    pub fn step(
        &mut self,
        params: &TriggerParams<T>,
        t: T,
        s: &[T],
        sdot: &[T],
        s_ref: &[T],
    ) -> Decision<T> {
        let tt = params.time_threshold(t);
        self.step_with(params, tt, t, s, sdot, s_ref)
    }

    /// [`TriggerState::step`] with `tt = params.time_threshold(t)` computed by the caller
    /// (once for all the agents with these parameters); the same numbers.
    #[inline(always)]
    pub fn step_with(
        &mut self,
        params: &TriggerParams<T>,
        tt: T,
        t: T,
        s: &[T],
        sdot: &[T],
        s_ref: &[T],
    ) -> Decision<T> {
        let elapsed = t - self.t_last;
        let clock = Elapsed {
            since_event: elapsed,
            since_tick: t - self.t_prev,
            period: match params.rule {
                Rule::Periodic { h } => elapsed_reached(elapsed, h),
                _ => false,
            },
            dwell: elapsed_reached(elapsed, params.min_interval),
            heartbeat: elapsed_reached(elapsed, params.max_interval),
        };
        self.step_clocked(params, tt, t, clock, s, sdot, s_ref)
    }

    /// [`TriggerState::step_with`] for a caller that measures the intervals on its own
    /// clock (the [`Agent`](crate::Agent) counts integer ticks, exact on any horizon):
    /// `clock` says how long it has been and which intervals have passed; `t` is only
    /// recorded. The same decision as `step_with` when `clock` holds what `step_with`
    /// derives from `t`.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)] // step_with's arguments and the clock
    pub fn step_clocked(
        &mut self,
        params: &TriggerParams<T>,
        tt: T,
        t: T,
        clock: Elapsed<T>,
        s: &[T],
        sdot: &[T],
        s_ref: &[T],
    ) -> Decision<T> {
        let (value, threshold, signal, w) = self.evaluate(params, tt, &clock, s, sdot, s_ref);
        let g = value - threshold;
        let reason = params.decide(&clock, g);
        let fired = reason != Reason::None;
        if let Rule::Dynamic { delta, .. } = params.rule {
            // After an event the gap is zero, so the held input is delta |s|.
            self.w_prev = if fired { delta * norm(s) } else { w };
        }
        self.t_prev = t;
        if fired {
            self.t_last = t;
        }
        Decision {
            fired,
            reason,
            signal,
            g,
            threshold,
        }
    }

    /// Returns (value, threshold, signal seen, w) with `g = value - threshold`.
    /// Advances `eta` by `clock.since_tick` for the dynamic rule (exact for the input
    /// held since the previous tick).
    #[inline(always)] // so that the state dimension is the caller's constant
    fn evaluate(
        &mut self,
        params: &TriggerParams<T>,
        tt: T,
        clock: &Elapsed<T>,
        s: &[T],
        sdot: &[T],
        s_ref: &[T],
    ) -> (T, T, T, T) {
        if let Rule::Dynamic { lambda, .. } = params.rule {
            // eta' = -lambda eta + w with w held from the previous tick: exact update.
            let h = clock.since_tick;
            let decay = (-lambda * h).exp();
            let gain = -(-lambda * h).exp_m1() / lambda; // (1 - e^{-lambda h}) / lambda
            self.eta = decay * self.eta + gain * self.w_prev;
        }
        params.measure(tt, clock.since_event, self.eta, s, sdot, s_ref)
    }
}

impl<T: Real> TriggerParams<T> {
    /// The rule's trigger function at one instant, changing nothing: returns (value,
    /// threshold, signal seen, w) with `g = value - threshold`. `tt` is
    /// [`TriggerParams::time_threshold`] at that instant, `since_event` the time since the
    /// last event, `eta` the dynamic rule's internal variable there (ignored by the other
    /// rules) and `w = delta |s| - |eps|` the dynamic rule's input (0 for the others).
    /// The sampled harness advances `eta` itself; the located one integrates it.
    #[inline(always)]
    pub fn measure(
        &self,
        tt: T,
        since_event: T,
        eta: T,
        s: &[T],
        sdot: &[T],
        s_ref: &[T],
    ) -> (T, T, T, T) {
        let gap = self.mode == SignalMode::Gap;
        let zero = T::zero();
        match self.rule {
            Rule::Sinha2017 { g1, g2, .. } => {
                // |g1 s + g2 s'^2| on the level, or on the gap eps = s_ref - s (eps' = -s').
                if s.len() == 1 {
                    // One component: the absolute values themselves (the square root of
                    // a square is the absolute value to the last bit wherever the square
                    // neither overflows nor underflows; here there is no square at all).
                    let v = if gap { s_ref[0] - s[0] } else { s[0] };
                    let c = g1 * v + g2 * sdot[0] * sdot[0];
                    return (c.abs(), tt, v.abs(), zero);
                }
                let mut acc = zero;
                let mut sig = zero;
                for j in 0..s.len() {
                    let v = if gap { s_ref[j] - s[j] } else { s[j] };
                    let c = g1 * v + g2 * sdot[j] * sdot[j];
                    acc += c * c;
                    sig += v * v;
                }
                // tt = c0 + c1 exp(-beta t)
                (acc.sqrt(), tt, sig.sqrt(), zero)
            }
            Rule::Periodic { h } => {
                let sig = if gap { gap_norm(s, s_ref) } else { norm(s) };
                (since_event, h, sig, zero)
            }
            Rule::Static { c0 } => {
                let sig = if gap { gap_norm(s, s_ref) } else { norm(s) };
                (sig, c0, sig, zero)
            }
            Rule::Relative { delta, c0 } => {
                let eps = gap_norm(s, s_ref);
                (eps, delta * norm(s) + c0, eps, zero)
            }
            Rule::Decaying { .. } => {
                // tt = c0 + c1 exp(-beta t)
                let eps = gap_norm(s, s_ref);
                (eps, tt, eps, zero)
            }
            Rule::Dynamic { delta, theta, .. } => {
                let eps = gap_norm(s, s_ref);
                let w = delta * norm(s) - eps;
                // fire when eta + theta w <= 0  <=>  -theta w - eta >= 0
                (-theta * w, eta, eps, w)
            }
        }
    }

    /// Why a trigger with these parameters fires with function value `g` when `clock`
    /// says which intervals have passed: [`Reason::Trigger`] when the rule fires past
    /// the dwell time, else [`Reason::Heartbeat`] when the heartbeat is due, else
    /// [`Reason::None`].
    #[inline]
    pub fn decide(&self, clock: &Elapsed<T>, g: T) -> Reason {
        Reason::of_flags(self.fires(clock, g))
    }

    /// [`TriggerParams::decide`] as two flags without a branch: whether the rule fires
    /// past the dwell time (the reason is `trigger`) and whether the heartbeat is due
    /// (the reason is `heartbeat` if the rule does not fire).
    #[inline(always)]
    pub(crate) fn fires(&self, clock: &Elapsed<T>, g: T) -> (bool, bool) {
        let rule_fires = match self.rule {
            Rule::Periodic { .. } => clock.period,
            _ => g >= T::zero(),
        };
        (rule_fires & clock.dwell, clock.heartbeat)
    }

    /// [`TriggerParams::decide`] `elapsed` after the last event on the harness's clock
    /// (the interval tests of `step_with`), with the dwell time `min_interval`: the
    /// scenario's, or a longer one imposed on a Zeno follower.
    #[inline]
    pub fn reason(&self, elapsed: T, g: T, min_interval: T) -> Reason {
        let clock = Elapsed {
            since_event: elapsed,
            since_tick: T::zero(),
            period: match self.rule {
                Rule::Periodic { h } => elapsed_reached(elapsed, h),
                _ => false,
            },
            dwell: elapsed_reached(elapsed, min_interval),
            heartbeat: elapsed_reached(elapsed, self.max_interval),
        };
        self.decide(&clock, g)
    }
}

#[inline]
fn gap_norm<T: Real>(s: &[T], s_ref: &[T]) -> T {
    if s.len() == 1 {
        return (s_ref[0] - s[0]).abs();
    }
    let mut acc = T::zero();
    for j in 0..s.len() {
        let d = s_ref[j] - s[j];
        acc += d * d;
    }
    acc.sqrt()
}
