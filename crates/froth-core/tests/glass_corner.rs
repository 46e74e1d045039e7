//! Liquid in a glass's inside bottom corner, where the wall meets the floor at a right angle:
//! a lattice filled to both walls starts at rest density and stays there. The half-space
//! boundary volume sees only the nearest of the two faces; there the corner's particles lacked
//! 13 % of their density, the pressure solve pulled them into the corner, and the paper-scale
//! ale diverged in it (docs/reproduction.md, "At the paper's scale: the ale").

mod common;
use froth_core::params::*;
use froth_core::solids::{Shape, SolidParams};
use froth_core::{DQuat, DVec3, World};

const R: f64 = 0.0005;
/// The glass's inner radius: so large that over a support (2 mm) its wall is flat to 0.2 um,
/// and a lattice fits the corner exactly.
const RADIUS: f64 = 10.0;
const FLOOR: f64 = 0.01;

fn corner_world(gravity: bool) -> World {
    let profile = vec![
        [0.0, 0.0],
        [RADIUS + 0.005, 0.0],
        [RADIUS + 0.005, 0.1],
        [RADIUS, 0.1],
        [RADIUS, FLOOR],
        [0.0, FLOOR],
    ];
    let glass = SolidParams {
        name: "glass".into(),
        shape: Shape::Revolved { profile },
        position: DVec3::ZERO,
        rotation: DQuat::IDENTITY,
        motion: None,
        no_slip: false,
    };
    let mut liquid = common::liquid(R, common::dfsph());
    liquid.viscosity = Viscosity::Laminar { kinematic: 1e-4 };
    let p = WorldParams {
        liquid,
        gravity: if gravity {
            DVec3::new(0.0, 0.0, -9.81)
        } else {
            DVec3::ZERO
        },
        domain_min: DVec3::new(RADIUS - 0.03, -0.02, FLOOR - 0.005),
        domain_max: DVec3::new(RADIUS + 0.01, 0.02, FLOOR + 0.03),
        // A block reaching into the glass's wall: the fill keeps the lattice points one radius
        // or more off it, so the corner's edge of particles is one radius from both faces.
        fluid_blocks: vec![FluidBlock {
            min: DVec3::new(RADIUS - 0.016, -0.008, FLOOR),
            max: DVec3::new(RADIUS + 0.004, 0.008, FLOOR + 0.008),
            velocity: DVec3::ZERO,
            gas: 0.0,
        }],
        solids: vec![glass],
        threads: 2,
        ..Default::default()
    };
    World::new(p).unwrap()
}

/// The particles of the corner's edge (one radius from the wall and the floor), away from the
/// block's free ends.
fn corner_edge(w: &World) -> Vec<usize> {
    let x = &w.liquid().x;
    (0..x.len())
        .filter(|&i| {
            let p = x[i];
            let wall = RADIUS - (p.x * p.x + p.y * p.y).sqrt();
            wall < 1.5 * R && p.z - FLOOR < 1.5 * R && p.y.abs() < 0.004
        })
        .collect()
}

#[test]
fn the_corner_of_a_filled_glass_is_at_rest_density() {
    let mut w = corner_world(false);
    let edge = corner_edge(&w);
    assert!(edge.len() >= 7, "corner edge particles: {}", edge.len());
    let rho = w.densities();
    let rho0 = w.params().liquid.rest_density;
    // Along a flat wall the calibration gives the rest density to 0.1 %; at the edge the
    // narrowed wall kernel's quarter space is not the lattice's, so a little more. The
    // half-space form gave 0.87 rho0 here (the floor's half space only).
    let worst = edge
        .iter()
        .map(|&i| (rho[i] / rho0 - 1.0).abs())
        .fold(0.0, f64::max);
    println!(
        "corner edge: {} particles, worst |rho / rho0 - 1| = {worst:.4}",
        edge.len()
    );
    assert!(
        worst < 0.02,
        "the corner's edge is {worst} off the rest density"
    );
}

#[test]
fn liquid_in_the_corner_stays_out_of_it() {
    // Under gravity for 0.1 s: the edge's particles stay about one radius from both faces and
    // the liquid beside them near the rest density. With the half-space form they were drawn
    // in towards the edge, to 0.74 r of both faces.
    let mut w = corner_world(true);
    let ids: Vec<u64> = corner_edge(&w).iter().map(|&i| w.liquid().id[i]).collect();
    while w.time() < 0.1 - 1e-12 {
        w.step(0.1 - w.time()).unwrap();
    }
    let rho = w.densities();
    let rho0 = w.params().liquid.rest_density;
    let x = &w.liquid().x;
    let id = &w.liquid().id;
    let mut closest: f64 = f64::INFINITY;
    for (i, p) in x.iter().enumerate() {
        if ids.contains(&id[i]) {
            let wall = RADIUS - (p.x * p.x + p.y * p.y).sqrt();
            closest = closest.min(wall.max(p.z - FLOOR));
        }
    }
    let near: Vec<usize> = (0..x.len())
        .filter(|&i| {
            let p = x[i];
            RADIUS - (p.x * p.x + p.y * p.y).sqrt() < 3.0 * R
                && p.z - FLOOR < 3.0 * R
                && p.y.abs() < 0.004
        })
        .collect();
    let densest = near.iter().map(|&i| rho[i] / rho0).fold(0.0, f64::max);
    println!("edge particles' farther face at least {:.3} r away; densest near the edge {densest:.4} rho0", closest / R);
    assert!(
        closest > 0.8 * R,
        "an edge particle is {:.3} r from both faces",
        closest / R
    );
    assert!(densest < 1.02, "the corner is {densest} rho0 dense");
}
