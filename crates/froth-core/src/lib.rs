//! froth-core: the engine of froth. Structure-of-arrays particle data, rayon parallelism, no IO.
//!
//! Units are SI throughout: metres, seconds, kilograms, pascals. Gravity points along -z.

pub mod bubbles;
pub mod emitters;
pub mod kernel;
pub mod liquid;
pub mod nucleation;
pub mod params;
pub mod random;
pub mod reduce;
pub mod solids;
pub mod store;
pub mod transfer;
pub mod world;

pub use glam::{DQuat, DVec3};
pub use world::World;

#[derive(Debug, thiserror::Error)]
pub enum FrothError {
    #[error("{0}")]
    Setup(String),
    #[error("the simulation diverged at step {step} (t = {time:.6} s), particle id {particle}: {detail}")]
    Diverged {
        step: u64,
        time: f64,
        particle: u64,
        detail: String,
    },
}
