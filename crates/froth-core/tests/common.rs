//! Shared scene builders for the engine's behaviour tests.
#![allow(dead_code)]

use froth_core::params::*;
use froth_core::solids::{Shape, SolidParams};
use froth_core::{DQuat, DVec3};

pub fn liquid(r: f64, pressure: PressureSolver) -> LiquidParams {
    LiquidParams {
        particle_radius: r,
        pressure,
        viscosity: Viscosity::Laminar { kinematic: 1e-5 },
        ..Default::default()
    }
}

pub fn dfsph() -> PressureSolver {
    PressureSolver::default()
}

pub fn tank(min: DVec3, max: DVec3) -> SolidParams {
    SolidParams {
        name: "tank".into(),
        shape: Shape::Container {
            min,
            max,
            wall: 0.05,
            open_top: true,
        },
        position: DVec3::ZERO,
        rotation: DQuat::IDENTITY,
        motion: None,
        no_slip: false,
    }
}

/// A column of water of `size` standing in a tank of the same footprint.
pub fn column(r: f64, size: DVec3, pressure: PressureSolver, threads: usize) -> WorldParams {
    WorldParams {
        liquid: liquid(r, pressure),
        domain_min: DVec3::splat(-0.1),
        domain_max: size + DVec3::new(0.1, 0.1, 0.3),
        fluid_blocks: vec![FluidBlock {
            min: DVec3::ZERO,
            max: size,
            velocity: DVec3::ZERO,
            gas: 0.0,
        }],
        solids: vec![tank(DVec3::ZERO, DVec3::new(size.x, size.y, size.z + 0.1))],
        threads,
        ..Default::default()
    }
}
