//! The agent's clock: integer ticks of a fixed period, so that interval tests are exact.
//!
//! An agent that kept its time in `T` would lose ticks on a long horizon: in `f32`,
//! `t = 1e5` s has a resolution of 7.8 ms, so `t - t_last >= h` at 1 kHz is decided on
//! rounded times. [`TickClock`] counts ticks in a `u64` instead and converts each interval
//! (the periodic rule's period, the dwell time, the heartbeat) into a whole number of
//! ticks once; the tests at every tick compare integers. Only the absolute time handed to
//! the agent's drift and to a decaying threshold is `T`, with `T`'s resolution.

use crate::error::{AgentError, ConfigError, positive};
use crate::real::Real;
use crate::rule::{Rule, TriggerParams};
use crate::trigger::Elapsed;

/// A trigger's intervals in ticks of `dt`, and the ticks of the last event and the last
/// call. `u64::MAX` ticks stands for an interval that never passes (`inf`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct TickClock<T> {
    dt: T,
    period: u64,
    dwell: u64,
    heartbeat: u64,
    last_event: u64,
    previous: u64,
    started: bool,
}

impl<T: Real> TickClock<T> {
    /// A clock of period `dt > 0` for a trigger with `params`, not started.
    pub(crate) fn new(dt: T, params: &TriggerParams<T>) -> Result<Self, ConfigError> {
        positive("dt", dt)?;
        let period = match params.rule() {
            Rule::Periodic { h } => ticks(*h, dt),
            _ => u64::MAX,
        };
        Ok(Self {
            dt,
            period,
            dwell: ticks(params.min_interval(), dt),
            heartbeat: ticks(params.max_interval(), dt),
            last_event: 0,
            previous: 0,
            started: false,
        })
    }

    /// The tick period.
    pub(crate) fn dt(&self) -> T {
        self.dt
    }

    /// The time of `tick`, `tick * dt` in `T` (rounded to `T`'s resolution).
    #[inline]
    pub(crate) fn time(&self, tick: u64) -> T {
        from_ticks::<T>(tick) * self.dt
    }

    /// The tick of the last event, or `None` before the first.
    pub(crate) fn last_event(&self) -> Option<u64> {
        self.started.then_some(self.last_event)
    }

    /// Starts (or restarts) the clock with an event at `tick`.
    pub(crate) fn start(&mut self, tick: u64) {
        self.started = true;
        self.last_event = tick;
        self.previous = tick;
    }

    /// The intervals at `tick`, which must come after the previous call.
    #[inline]
    pub(crate) fn elapsed(&self, tick: u64) -> Result<Elapsed<T>, AgentError> {
        if !self.started {
            return Err(AgentError::NotStarted);
        }
        if tick <= self.previous {
            return Err(AgentError::TickNotAdvancing {
                tick,
                previous: self.previous,
            });
        }
        let since = tick - self.last_event;
        Ok(Elapsed {
            since_event: from_ticks::<T>(since) * self.dt,
            since_tick: from_ticks::<T>(tick - self.previous) * self.dt,
            period: since >= self.period,
            dwell: since >= self.dwell,
            heartbeat: since >= self.heartbeat,
        })
    }

    /// Records the call at `tick` (after [`TickClock::elapsed`] accepted it).
    #[inline]
    pub(crate) fn advance(&mut self, tick: u64, fired: bool) {
        self.previous = tick;
        if fired {
            self.last_event = tick;
        }
    }
}

/// `n` as `T` (rounded to `T` above its integer range: 2^24 for `f32`).
#[inline]
fn from_ticks<T: Real>(n: u64) -> T {
    T::from_u64(n).unwrap_or_else(T::zero)
}

/// The smallest number of ticks `n` with `n dt >= interval (1 - slack)`: the interval
/// tests of README, Semantics (`t - t_last >= h - 1e-9 h`) on the tick grid, with the
/// slack widened to 4 units in the last place where `T` cannot resolve 1e-9 (`f32`), so
/// that `h = 10 dt` is 10 ticks despite the rounding of `h / dt`. `inf` (and anything
/// beyond `u64`) is `u64::MAX`, an interval that never passes.
pub(crate) fn ticks<T: Real>(interval: T, dt: T) -> u64 {
    let four = T::one() + T::one() + T::one() + T::one();
    let slack = nalgebra::convert::<f32, T>(1e-9).max(four * T::default_epsilon());
    let ratio = interval / dt;
    let target = ratio - ratio * slack;
    if !ratio.is_finite() || target > from_ticks::<T>(u64::MAX) {
        return u64::MAX;
    }
    if target <= T::zero() {
        return 0;
    }
    // Bisection on the integers instead of a float-to-integer conversion `Real` lacks:
    // from_ticks is monotonic, so the smallest n with from_ticks(n) >= target is found.
    let (mut lo, mut hi) = (0u64, u64::MAX);
    while lo < hi {
        let mid = lo + (hi - lo) / 2;
        if from_ticks::<T>(mid) >= target {
            hi = mid;
        } else {
            lo = mid + 1;
        }
    }
    lo
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn intervals_in_ticks() {
        // Hand-counted: h / dt rounded either way in T is still the whole number.
        assert_eq!(ticks(0.01f32, 0.001), 10);
        assert_eq!(ticks(0.01f64, 0.001), 10);
        assert_eq!(ticks(0.003f32, 0.001), 3);
        assert_eq!(ticks(0.3f32, 0.1), 3);
        assert_eq!(ticks(0.3f64, 0.1), 3);
        assert_eq!(ticks(0.0105f32, 0.001), 11);
        assert_eq!(ticks(0.0005f64, 0.001), 1);
        assert_eq!(ticks(0.0f32, 0.001), 0);
        assert_eq!(ticks(f32::INFINITY, 0.001), u64::MAX);
        assert_eq!(ticks(1e30f32, 1e-9), u64::MAX);
        assert_eq!(ticks(1e6f64, 1.0), 1_000_000);
        // The harness's slack in f64: within 1e-9 h of 10 dt is 10 ticks.
        assert_eq!(ticks(0.0100000000001f64, 0.001), 10);
        assert_eq!(ticks(0.01000001f64, 0.001), 11);
    }
}
