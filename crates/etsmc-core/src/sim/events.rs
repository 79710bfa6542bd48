//! How a run sees its triggers (README, "Sampled or located events"): at the grid points
//! (`simulation.events = "sampled"`, the default) or at the instants their functions
//! cross zero (`"located"`), with the integrator, tolerances and Zeno options of a
//! located run, validated once.

use std::format;

use super::dopri::Method;
use super::error::SimError;

/// The most followers a located run takes. Every event of any follower stops the
/// integration of all of them and every follower's `g` is evaluated at every watch point
/// of every step, on one thread: the cost grows as N^2 (N followers firing, each stop
/// costing O(N)). Above this many, use the sampled path (`events = "sampled"`), which
/// runs data-parallel over agents.
pub const LOCATED_LIMIT: usize = 256;

/// What a located run does when a follower is Zeno (README, "Zeno").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum OnZeno {
    /// Stop with an error (Python: `ZenoError`).
    Error,
    /// End the run there; the result says so.
    Stop,
    /// Give the follower the dwell time `zeno_dwell` from then on and go on.
    Regularize,
}

impl OnZeno {
    /// The name used in scenario files.
    pub fn name(&self) -> &'static str {
        match self {
            OnZeno::Error => "error",
            OnZeno::Stop => "stop",
            OnZeno::Regularize => "regularize",
        }
    }
}

/// The options of a located run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Located {
    /// The integrator.
    pub method: Method,
    /// Relative and absolute tolerance of `dopri5`, `> 0`.
    pub rtol: f64,
    /// See `rtol`.
    pub atol: f64,
    /// How close a located event time is to the true one (seconds, `> 0`).
    pub event_tol: f64,
    /// A follower whose last `zeno_count` inter-event times are all below `zeno_tol` is
    /// Zeno (`>= 2`).
    pub zeno_count: usize,
    /// See `zeno_count` (seconds, `> 0`).
    pub zeno_tol: f64,
    /// What to do then.
    pub on_zeno: OnZeno,
    /// The dwell time `regularize` imposes (seconds, `> 0`).
    pub zeno_dwell: f64,
}

/// The defaults of a located run with step `dt` (docs/scenario.md).
pub const DEFAULT_RTOL: f64 = 1e-8;
/// See [`DEFAULT_RTOL`].
pub const DEFAULT_ATOL: f64 = 1e-10;
/// See [`DEFAULT_RTOL`].
pub const DEFAULT_EVENT_TOL: f64 = 1e-10;
/// See [`DEFAULT_RTOL`].
pub const DEFAULT_ZENO_COUNT: usize = 50;
/// See [`DEFAULT_RTOL`].
pub const DEFAULT_ZENO_TOL: f64 = 1e-9;

impl Located {
    /// The defaults for step `dt` (`zeno_dwell = dt`).
    pub fn defaults(dt: f64) -> Located {
        Located {
            method: Method::Dopri5,
            rtol: DEFAULT_RTOL,
            atol: DEFAULT_ATOL,
            event_tol: DEFAULT_EVENT_TOL,
            zeno_count: DEFAULT_ZENO_COUNT,
            zeno_tol: DEFAULT_ZENO_TOL,
            on_zeno: OnZeno::Error,
            zeno_dwell: dt,
        }
    }

    /// Checks every number (the error names the `simulation.*` field and the value) and
    /// the number of followers.
    pub(crate) fn check(&self, followers: usize) -> Result<(), SimError> {
        let positive = |key: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(SimError::config(
                    format!("simulation.{key}"),
                    format!("must be finite and > 0, got {v}"),
                ))
            }
        };
        positive("rtol", self.rtol)?;
        positive("atol", self.atol)?;
        positive("event_tol", self.event_tol)?;
        positive("zeno_tol", self.zeno_tol)?;
        positive("zeno_dwell", self.zeno_dwell)?;
        if self.rtol < 1e-14 {
            return Err(SimError::config(
                "simulation.rtol",
                format!(
                    "must be >= 1e-14 (below it the error estimate is rounding noise), got {}",
                    self.rtol
                ),
            ));
        }
        if self.zeno_count < 2 {
            return Err(SimError::config(
                "simulation.zeno_count",
                format!(
                    "must be >= 2 (the Zeno time is estimated from the last two inter-event times), got {}",
                    self.zeno_count
                ),
            ));
        }
        if followers > LOCATED_LIMIT {
            return Err(SimError::config(
                "simulation.events",
                format!(
                    "located events take at most {LOCATED_LIMIT} followers, got {followers}: every event stops the integration of all followers and every follower's trigger is watched on every step, on one thread, so the cost grows as N^2; use events = \"sampled\" for large swarms"
                ),
            ));
        }
        Ok(())
    }
}

/// When a run evaluates its triggers.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Events {
    /// At the grid points `k dt` (fixed-step RK4).
    #[default]
    Sampled,
    /// At the instants their functions cross zero.
    Located(Located),
}

impl Events {
    /// The name used in scenario files.
    pub fn name(&self) -> &'static str {
        match self {
            Events::Sampled => "sampled",
            Events::Located(_) => "located",
        }
    }
}
