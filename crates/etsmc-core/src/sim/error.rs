//! Errors of the simulation harness: bad configuration, bad graphs, failed runs.

use std::fmt;
use std::string::{String, ToString};
use std::vec::Vec;

use super::path::FieldPath;
use crate::error::ConfigError;
use crate::expr::ExprError;

/// Everything that can stop a scenario from being built or a run from finishing.
#[derive(Debug, Clone, PartialEq)]
pub enum SimError {
    /// A value failed validation. `field` is a path such as `followers[2].trigger.c0`.
    Config {
        /// Path of the offending field.
        field: FieldPath,
        /// What is wrong, with the value.
        message: String,
    },
    /// An expression does not compile.
    Expression {
        /// The field holding it, e.g. `followers[2].dynamics`.
        field: FieldPath,
        /// 1-based column of the fault in that field's source.
        column: usize,
        /// What is wrong.
        message: String,
    },
    /// The graph leaves followers unreachable from the leader (H is singular).
    Unreachable {
        /// The unreachable followers, numbered 1..N.
        followers: Vec<usize>,
    },
    /// A state became NaN or infinite.
    NonFinite {
        /// The agent (0 = leader).
        agent: usize,
        /// The time at which it was detected.
        t: f64,
        /// The offending value.
        value: f64,
        /// The agent's dynamics as given (`followers[3].dynamics = "log(x - 10)"`), when
        /// the model knows them.
        about: Option<String>,
    },
    /// Located events: a follower fires ever faster (README, "Zeno") and the scenario
    /// says `on_zeno = "error"`.
    Zeno {
        /// The follower (1..N).
        agent: usize,
        /// When it was found Zeno.
        t: f64,
        /// The estimated accumulation time of its events (`t` when it would fire
        /// continuously from `t` on).
        t_zeno: f64,
    },
    /// Located events: the adaptive step became too small, or too many steps in a row
    /// were rejected.
    StepSize {
        /// The agent with the largest error estimate (0 = leader).
        agent: usize,
        /// The time the integration could not get past.
        t: f64,
        /// The step size last tried.
        h: f64,
        /// `true`: more than 10^6 rejected steps in a row; `false`: step below
        /// `1e-14 max(1, |t|)`.
        rejected: bool,
    },
    /// The run was stopped from outside (e.g. Ctrl-C).
    Interrupted {
        /// The last completed time.
        t: f64,
    },
}

impl SimError {
    /// A configuration error at `field`.
    pub fn config(field: impl Into<FieldPath>, message: impl Into<String>) -> Self {
        SimError::Config {
            field: field.into(),
            message: message.into(),
        }
    }

    /// Wraps a core [`ConfigError`] under the path `prefix` (e.g. `trigger`).
    pub fn at(prefix: impl Into<FieldPath>, e: ConfigError) -> Self {
        let field = prefix.into().key(e.field());
        // The core's message starts with the bare field name; the path replaces it.
        let text = e.to_string();
        let prefix = std::format!("{}: ", e.field());
        let message = text.strip_prefix(&prefix).unwrap_or(&text).to_string();
        SimError::Config { message, field }
    }

    /// The offending field, for configuration errors.
    pub fn path(&self) -> Option<FieldPath> {
        match self {
            SimError::Config { field, .. } | SimError::Expression { field, .. } => {
                Some(field.clone())
            }
            SimError::Unreachable { .. } => Some(FieldPath::root().key("graph")),
            _ => None,
        }
    }

    /// The offending field as text (`followers[2].x0`), for configuration errors.
    pub fn field(&self) -> Option<String> {
        self.path().map(|p| p.to_string())
    }
}

/// A compile error of the expression in `e.field` (a path such as `followers[2].dynamics`).
impl From<ExprError> for SimError {
    fn from(e: ExprError) -> Self {
        SimError::Expression {
            field: FieldPath::from(e.field.as_str()),
            column: e.column,
            message: e.message,
        }
    }
}

impl fmt::Display for SimError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SimError::Config { field, message } => write!(f, "{field}: {message}"),
            SimError::Expression {
                field,
                column,
                message,
            } => write!(f, "{field}: {message} at column {column}"),
            SimError::Unreachable { followers } => write!(
                f,
                "graph: followers {followers:?} are not reachable from the leader, so H = L + B is singular; pin them or add a path from a pinned follower"
            ),
            SimError::NonFinite {
                agent,
                t,
                value,
                about,
            } => {
                let who = if *agent == 0 {
                    String::from("the leader (agent 0)")
                } else {
                    std::format!("follower {agent}")
                };
                write!(f, "state of agent {agent} became {value} at t = {t}: {who}")?;
                if let Some(about) = about {
                    write!(f, ", {about}")?;
                }
                if value.is_nan() {
                    write!(
                        f,
                        "; NaN comes from an expression outside its domain: log or sqrt of a negative number, or a fractional power (^) of one (write cbrt(x) for a real cube root); or from inf - inf after a blow-up (try a smaller dt)"
                    )
                } else {
                    write!(
                        f,
                        "; an infinite state comes from a division by zero or a blow-up: a stiff or unstable system (try a smaller dt, or check the dynamics and the gain K)"
                    )
                }
            }
            SimError::Zeno { agent, t, t_zeno } => write!(
                f,
                "follower {agent} is Zeno at t = {t} (its events accumulate at t = {t_zeno}): its trigger would fire ever faster; set simulation.on_zeno = \"regularize\" (a dwell time of simulation.zeno_dwell from then on), or give the trigger a min_interval, or use events = \"sampled\""
            ),
            SimError::StepSize {
                agent,
                t,
                h,
                rejected,
            } => {
                let why = if *rejected {
                    String::from("more than 10^6 steps in a row were rejected")
                } else {
                    std::format!("the step size fell to {h:e}, below 1e-14 max(1, |t|)")
                };
                write!(
                    f,
                    "the located integration cannot get past t = {t}: {why}; agent {agent} has the largest error estimate (a stiff or non-smooth right-hand side: check its dynamics, loosen simulation.rtol / atol, or use method = \"rk4\" or events = \"sampled\")"
                )
            }
            SimError::Interrupted { t } => write!(f, "run interrupted at t = {t}"),
        }
    }
}

impl std::error::Error for SimError {}
