//! The engine's errors: one enum, each variant typed by what went wrong, so a front end can
//! tell bad input (exit 2), a run too large for the machine (exit 2, naming the parameter) and
//! a diverging simulation (exit 3) apart without reading messages.

use crate::guard::Divergence;

#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FrothError {
    /// A parameter the engine cannot work with (the scene crate rejects these first; this is
    /// the engine's own check for callers that build parameters themselves).
    #[error("{parameter} = {value}: {allowed}")]
    InvalidParameter {
        parameter: String,
        value: String,
        allowed: String,
    },
    /// An argument of a call (`step`, `add_bubble`, ...) outside what it accepts.
    #[error("{argument} = {value}: {allowed}")]
    InvalidArgument {
        argument: &'static str,
        value: String,
        allowed: String,
    },
    /// The run would not fit this machine, or not at all: named by the parameter that sets
    /// its size.
    #[error(
        "{what}: about {estimate} needs {needed}, more than the {limit} {limit_what}; {advice}"
    )]
    TooLarge {
        what: String,
        estimate: String,
        needed: String,
        limit: String,
        limit_what: String,
        advice: String,
    },
    /// A solid whose geometry cannot be used.
    #[error("solid '{solid}': {message}")]
    Geometry { solid: String, message: String },
    /// The thread pool could not be started.
    #[error("cannot start {threads} threads: {message}")]
    Threads { threads: usize, message: String },
    /// The simulation blew up; the diagnostic says where, why and what to change.
    #[error("{0}")]
    Diverged(Box<Divergence>),
    /// A saved state that cannot be restored into these parameters.
    #[error("the saved state does not fit this scene: {0}")]
    State(String),
}

impl FrothError {
    pub fn invalid_argument(argument: &'static str, value: impl std::fmt::Display, allowed: &str) -> Self {
        FrothError::InvalidArgument {
            argument,
            value: value.to_string(),
            allowed: allowed.to_string(),
        }
    }
}
