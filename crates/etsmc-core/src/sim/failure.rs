//! A run that stopped early ([`SimFailure`]): why, and what it computed up to then. The
//! sampled harness, its batches and the located runs all return it.

use std::boxed::Box;

use super::error::SimError;
use super::event_columns::EventColumns;
use super::record::{EventLog, SimOutput, Summary};
use super::scenario::Scenario;

/// A run that stopped early: the error and everything computed up to it (`E`: the event
/// log's form, as in [`SimOutput`]).
#[derive(Debug, Clone, PartialEq)]
pub struct SimFailure<E = EventLog> {
    /// Why it stopped.
    pub error: SimError,
    /// The result up to the last completed step (for [`SimError::Interrupted`]: the
    /// recorded columns only, with an empty summary).
    pub partial: Box<SimOutput<E>>,
}

impl SimFailure<EventColumns> {
    /// The failure with its partial result's event log widened ([`SimOutput::into_wide`]).
    pub fn into_wide(self) -> SimFailure {
        SimFailure {
            error: self.error,
            partial: Box::new(self.partial.into_wide()),
        }
    }
}

/// The failure of a run stopped before its first step (while `H` was factorized).
pub(crate) fn stopped_at_start(sc: &Scenario) -> SimFailure<EventColumns> {
    refused(sc, SimError::Interrupted { t: 0.0 })
}

/// The failure of a run that did not start, with `error`.
pub(crate) fn refused(sc: &Scenario, error: SimError) -> SimFailure<EventColumns> {
    SimFailure {
        error,
        partial: Box::new(SimOutput {
            m: sc.m,
            n: sc.graph.len(),
            dt: sc.dt,
            steps: 0,
            trajectory: None,
            events: None,
            summary: Summary::default(),
            zeno: None,
        }),
    }
}
