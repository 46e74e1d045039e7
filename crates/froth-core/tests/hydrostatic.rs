//! A column of water at rest: the density error stays within the solver tolerance, the pressure
//! follows rho g (H - z), and the water stays still.

mod common;
use froth_core::{DVec3, World};

/// Runs a 0.1 x 0.1 x 0.3 m column; returns the world and the largest mean speed over the last
/// quarter of the run.
fn run(pressure: froth_core::params::PressureSolver, t_end: f64) -> (World, f64) {
    let size = DVec3::new(0.1, 0.1, 0.3);
    let mut p = common::column(0.005, size, pressure, 2);
    // Viscosity damps the start-up transient of the lattice; 1e-3 m^2/s is the smallest that
    // does so within a second at this 1 cm resolution.
    p.liquid.viscosity = froth_core::params::Viscosity::Laminar { kinematic: 1e-3 };
    let mut w = World::new(p).unwrap();
    let mut mean_v_late: f64 = 0.0;
    while w.time() < t_end - 1e-12 {
        w.step(t_end - w.time()).unwrap();
        if w.time() > 0.75 * t_end {
            let vm = w.liquid().v.iter().map(|v| v.length()).sum::<f64>() / w.n_liquid() as f64;
            mean_v_late = mean_v_late.max(vm);
        }
    }
    (w, mean_v_late)
}

fn check_pressure(w: &mut World, tol_rel: f64) {
    let rho0 = w.params().liquid.rest_density;
    let g = 9.81;
    let top = w.liquid().x.iter().map(|x| x.z).fold(f64::MIN, f64::max)
        + w.params().liquid.particle_radius;
    let p = w.pressures();
    // Compare in the lower two thirds, away from the walls' first layer.
    let (mut err2, mut ref2, mut count) = (0.0, 0.0, 0);
    for (i, x) in w.liquid().x.iter().enumerate() {
        if x.z < 0.6 * top && x.x > 0.02 && x.x < 0.08 && x.y > 0.02 && x.y < 0.08 {
            let expect = rho0 * g * (top - x.z);
            err2 += (p[i] - expect).powi(2);
            ref2 += expect * expect;
            count += 1;
        }
    }
    let rel = (err2 / ref2).sqrt();
    println!("pressure rms relative error {rel:.4} over {count} particles, top {top:.4}");
    assert!(count > 100);
    assert!(rel < tol_rel, "pressure deviates from rho g h by {rel}");
}

#[test]
fn dfsph_column_is_hydrostatic_and_still() {
    // A stricter tolerance than the default: the noise a column keeps scales with it.
    let mut solver = common::dfsph();
    if let froth_core::params::PressureSolver::Dfsph {
        max_density_error, ..
    } = &mut solver
    {
        *max_density_error = 1e-4;
    }
    let (mut w, vmax) = run(solver, 1.5);
    let c = w.counters().clone();
    println!(
        "steps {} density err {:.2e} (worst {:.2e}) iters {} div iters {} vmax(late) {vmax:.4}",
        c.steps,
        c.density_error,
        c.worst_density_error,
        c.density_iterations,
        c.divergence_iterations
    );
    assert!(
        c.worst_density_error <= 1e-4 * 1.0001,
        "tolerance not met: {}",
        c.worst_density_error
    );
    let rho = w.densities();
    let mean = rho.iter().sum::<f64>() / rho.len() as f64;
    println!("mean density {mean:.3}");
    // 2 cm/s is about 1 % of the free-fall speed sqrt(2 g H) of the column (2.4 m/s).
    assert!(vmax < 0.02, "still water moved at a mean {vmax} m/s");
    assert!((mean - 1000.0).abs() < 5.0, "mean density {mean}");
    // At this tolerance the smooth (hydrostatic) mode of the pressure is far from converged: it
    // barely moves the densities, so a mean-density criterion accepts it. The pressure profile is
    // checked at a tight tolerance in `dfsph_pressure_converges_to_rho_g_h`.
}

#[test]
fn wcsph_column_is_hydrostatic() {
    let pressure = froth_core::params::PressureSolver::Wcsph {
        speed_of_sound: 30.0,
        exponent: 7.0,
    };
    let (mut w, vmax) = run(pressure, 1.0);
    println!(
        "wcsph steps {} mean compression {:.2e} vmax(late) {vmax:.4}",
        w.counters().steps,
        w.counters().density_error
    );
    // Weak compressibility: rho/rho0 - 1 ~ g H / c^2 = 0.3 % at the bottom.
    assert!(w.counters().density_error < 0.01);
    assert!(vmax < 0.02, "still water moved at a mean {vmax} m/s");
    check_pressure(&mut w, 0.1);
}

/// Solved tightly, DFSPH's pressure is the hydrostatic one: the pressure export is as accurate
/// as the tolerance asks (docs/design/pressure-solver.md).
#[test]
fn dfsph_pressure_converges_to_rho_g_h() {
    let mut solver = common::dfsph();
    if let froth_core::params::PressureSolver::Dfsph {
        max_density_error,
        max_iterations,
        ..
    } = &mut solver
    {
        *max_density_error = 1e-6;
        *max_iterations = 2000;
    }
    let size = DVec3::new(0.1, 0.1, 0.3);
    let mut p = common::column(0.005, size, solver, 2);
    p.liquid.viscosity = froth_core::params::Viscosity::Laminar { kinematic: 1e-3 };
    let mut w = World::new(p).unwrap();
    while w.time() < 0.05 - 1e-12 {
        w.step(0.05 - w.time()).unwrap();
    }
    check_pressure(&mut w, 0.05);
}

/// Stepped frame by frame (30 fps), a column at rest keeps its step. Regression: the last
/// step before a frame used to be halved (the frame limit was met in "at most two equal
/// steps"), and the constant-density solve, which corrects the density error left within its
/// tolerance by a velocity of about error * h / dt, then wrote the frame's water at up to twice
/// its speed (in `dfsph_column_is_hydrostatic_and_still`, whose run ends in such a step, the
/// mean speed rose from 0.8 to 2.3 cm/s in its last two steps).
#[test]
fn frames_do_not_shorten_the_step() {
    let size = DVec3::new(0.08, 0.08, 0.15);
    let mut p = common::column(0.005, size, common::dfsph(), 2);
    p.liquid.viscosity = froth_core::params::Viscosity::Laminar { kinematic: 1e-3 };
    let max_dt = p.time_step.max_dt;
    let mut w = World::new(p).unwrap();
    let fps = 30.0;
    let mut shortest = f64::MAX;
    for frame in 1..=15 {
        let t_frame = frame as f64 / fps;
        while w.time() < t_frame - 1e-12 {
            w.step(t_frame - w.time()).unwrap();
            shortest = shortest.min(w.counters().last_dt);
        }
    }
    println!("shortest step {shortest:.3e} s");
    // At rest the CFL step is the cap: 34 equal steps of 0.98 ms make a 33.3 ms frame (the
    // halved last step was 0.67 ms).
    assert!(
        shortest > 0.95 * max_dt,
        "a step of {shortest} s (cap {max_dt} s)"
    );
}

/// The coarse-grid correction (`liquid/pressure/coarse.rs`) takes out the smooth mode of the
/// constant-density solve's error, which the Jacobi preconditioner reduces by about one layer
/// an iteration. In a column 60 layers deep, over its first 30 steps (measured 2026-12-17),
/// 7.03 iterations a step fall to 2.40 and the mean speed from 2.2 to 1.4 cm/s. It is made
/// only while the liquid is slow (`coarse_courant`): a column released from rest, whose
/// Courant number grows past it, runs like one without it after that. Any thread count gives
/// the same bits.
#[test]
fn the_coarse_correction_cuts_a_deep_columns_iterations() {
    let run = |courant: f64, threads: usize, steps: usize| {
        let mut solver = common::dfsph();
        if let froth_core::params::PressureSolver::Dfsph { coarse_courant, .. } = &mut solver {
            *coarse_courant = courant;
        }
        let mut p = common::column(0.0025, DVec3::new(0.1, 0.1, 0.3), solver, threads);
        p.liquid.viscosity = froth_core::params::Viscosity::Laminar { kinematic: 1e-3 };
        let mut w = World::new(p).unwrap();
        let mut its = 0;
        for _ in 0..steps {
            w.step(f64::INFINITY).unwrap();
            its += w.counters().density_iterations;
        }
        let vm = w.liquid().v.iter().map(|v| v.length()).sum::<f64>() / w.n_liquid() as f64;
        (w, its as f64 / steps as f64, vm)
    };
    let default = match common::dfsph() {
        froth_core::params::PressureSolver::Dfsph { coarse_courant, .. } => coarse_courant,
        _ => unreachable!(),
    };
    let (_, its_on, v_on) = run(default, 2, 30);
    let (w_off, its_off, v_off) = run(0.0, 2, 30);
    println!(
        "iterations a step {its_on:.2} (without {its_off:.2}), mean speed {v_on:.4} ({v_off:.4}) \
         m/s over {} particles",
        w_off.n_liquid()
    );
    assert!(
        its_off > 5.0,
        "the column is not deep enough to tell: {its_off}"
    );
    assert!(its_on < 0.5 * its_off, "{its_on} against {its_off}");
    assert!(v_on < 0.75 * v_off, "{v_on} against {v_off}");
    // Above its Courant number the correction is not made: the same bits as without.
    let (fast, _, _) = run(1e-6, 2, 5);
    let (none, _, _) = run(0.0, 2, 5);
    assert!(
        fast.liquid().v == none.liquid().v,
        "made above its Courant number"
    );
    let (a, _, _) = run(default, 1, 5);
    let (b, _, _) = run(default, 3, 5);
    assert!(
        a.liquid().x == b.liquid().x && a.liquid().v == b.liquid().v,
        "1 and 3 threads differ"
    );
}
