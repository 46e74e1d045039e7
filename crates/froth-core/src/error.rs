//! The engine's errors: one enum, each variant typed by what went wrong, so a front end can
//! tell bad input (exit 2), a run too large for the machine (exit 2, naming the parameter) and
//! a diverging simulation (exit 3) apart without reading messages.

use crate::counters::Stage;
use glam::DVec3;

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
    /// its size (`parameter` reads "liquid.particle_radius = 0.001 m").
    #[error("{parameter}: {message}")]
    TooLarge { parameter: String, message: String },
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
    pub fn invalid_argument(
        argument: &'static str,
        value: impl std::fmt::Display,
        allowed: &str,
    ) -> Self {
        FrothError::InvalidArgument {
            argument,
            value: value.to_string(),
            allowed: allowed.to_string(),
        }
    }
}

/// Which kind of particle failed a check.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Liquid,
    Bubble,
}

impl Kind {
    pub fn name(self) -> &'static str {
        match self {
            Kind::Liquid => "liquid particle",
            Kind::Bubble => "bubble",
        }
    }
}

/// A neighbour of the failed particle at the moment of failure.
#[derive(Clone, Debug)]
pub struct Neighbour {
    pub id: u64,
    pub distance: f64,
    pub velocity: DVec3,
}

/// Where, when and why a run diverged.
#[derive(Clone, Debug)]
pub struct Divergence {
    pub step: u64,
    pub time: f64,
    pub stage: Stage,
    /// The particle or bubble that failed (`None` for a failure of the liquid as a whole).
    pub kind: Option<Kind>,
    pub id: u64,
    pub position: DVec3,
    pub velocity: DVec3,
    /// What is wrong ("its velocity is not finite", "it moves at 3.1e3 m/s ...").
    pub problem: String,
    pub neighbours: Vec<Neighbour>,
    pub cause: String,
    pub suggestion: String,
}

impl std::fmt::Display for Divergence {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "the simulation diverged at step {} (t = {:.6} s), in stage {}: ",
            self.step,
            self.time,
            self.stage.name()
        )?;
        match self.kind {
            Some(k) => write!(
                f,
                "{} id {} at {} m, velocity {} m/s: {}",
                k.name(),
                self.id,
                vec3(self.position),
                vec3(self.velocity),
                self.problem
            )?,
            None => write!(f, "{}", self.problem)?,
        }
        if !self.neighbours.is_empty() {
            write!(f, "\n  nearest neighbours:")?;
            for n in &self.neighbours {
                write!(
                    f,
                    "\n    id {} at {:.3} mm, velocity {} m/s",
                    n.id,
                    n.distance * 1e3,
                    vec3(n.velocity)
                )?;
            }
        }
        write!(
            f,
            "\n  likely cause: {}\n  try: {}",
            self.cause, self.suggestion
        )
    }
}

fn vec3(v: DVec3) -> String {
    format!("[{:.4e}, {:.4e}, {:.4e}]", v.x, v.y, v.z)
}
