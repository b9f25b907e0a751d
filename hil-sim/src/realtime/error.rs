//! Why a real-time run failed.

use std::fmt;

use crate::rig::SimError;
use crate::scenario::ScenarioError;

/// Why a real-time run failed.
#[derive(Debug)]
pub enum RealtimeError {
    Scenario(ScenarioError),
    /// `mmt-host` not found or not startable.
    Host(String),
    /// A pseudo-terminal could not be created or used.
    Pty(String),
    /// No handshake within the startup timeout.
    Handshake(String),
    /// The plants left their valid range.
    Sim(String),
    Io(String),
}

impl fmt::Display for RealtimeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RealtimeError::Scenario(e) => write!(f, "{e}"),
            RealtimeError::Host(m) => write!(f, "mmt-host: {m}"),
            RealtimeError::Pty(m) => write!(f, "pseudo-terminal: {m}"),
            RealtimeError::Handshake(m) => write!(f, "handshake: {m}"),
            RealtimeError::Sim(m) => write!(f, "simulation: {m}"),
            RealtimeError::Io(m) => write!(f, "{m}"),
        }
    }
}

impl std::error::Error for RealtimeError {}

impl From<SimError> for RealtimeError {
    fn from(e: SimError) -> Self {
        RealtimeError::Sim(e.to_string())
    }
}

impl From<ScenarioError> for RealtimeError {
    fn from(e: ScenarioError) -> Self {
        RealtimeError::Scenario(e)
    }
}
