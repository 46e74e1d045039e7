//! A deep tank of still liquid at the paper's resolution, stepped as the physical stout after
//! its pour was (steps up to 1 ms, its viscosity and no-slip walls): the liquid at the floor
//! must stay at its rest density. With steps of 1 ms the floor's and the corners' particles
//! squeezed themselves on and off by up to 14 % (the stout's mug corner by 58 %), until the
//! pressure step limit (`PRESSURE_COURANT` in `world.rs`; docs/reproduction.md, "Long steps
//! squeezed the floor and the corner").

mod common;
use froth_core::params::*;
use froth_core::random::uniform;
use froth_core::{DVec3, World};

#[test]
fn a_deep_still_liquid_at_long_steps_keeps_its_floor_at_rest_density() {
    // 32 x 32 mm, 0.12 m deep (the stout's depth), r = 0.8 mm: 30,000 particles.
    let r = 0.0008;
    let mut p = common::column(r, DVec3::new(0.032, 0.032, 0.12), common::dfsph(), 2);
    p.liquid.viscosity = Viscosity::Laminar { kinematic: 1e-4 };
    p.liquid.wall_viscosity = 1e-4;
    p.solids[0].no_slip = true;
    p.time_step.max_dt = 1e-3;
    let mut w = World::new(p).unwrap();
    // The lattice stirred by 0.1 m/s at most, so that it does not stay a lattice (a poured
    // liquid is none): a perfect lattice's wall layer balances its pressure exactly.
    let v: Vec<DVec3> = (0..w.n_liquid() as u64)
        .map(|i| {
            let u = |k| uniform(11, 3, i, k, 0) - 0.5;
            DVec3::new(u(0), u(1), u(2)) * 0.2
        })
        .collect();
    w.set_liquid_velocities(&v).unwrap();
    let rho0 = w.params().liquid.rest_density;
    let (t_end, mut steps, mut squeezed) = (0.2, 0, 0);
    let mut densest: f64 = 0.0;
    while w.time() < t_end - 1e-12 {
        w.step(t_end - w.time()).unwrap();
        if w.time() > 0.1 {
            // The stirring has settled by then.
            let d = w.densities().iter().fold(0.0f64, |a, &x| a.max(x / rho0));
            densest = densest.max(d);
            squeezed += (d > 1.03) as usize;
            steps += 1;
        }
    }
    println!("0.1-0.2 s: {steps} steps, densest {densest:.4} rho0, {squeezed} steps with a particle over 1.03 rho0");
    // Measured: 1.1365 rho0 and 45 of 102 steps over 1.03 with 1 ms steps; 1.0403 and 1 of 169
    // with the limit (its steps 0.59 ms).
    assert!(densest < 1.06, "a particle reached {densest} rho0");
    assert!(
        squeezed * 10 < steps,
        "{squeezed} of {steps} steps had a particle over 1.03 rho0"
    );
}
