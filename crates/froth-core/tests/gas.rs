//! Dissolved gas, eq. (8) in its conservative form: a Gaussian spreads as the analytic solution
//! of the diffusion equation (variance grows by 2 D t per axis) and the total is conserved.

mod common;
use froth_core::{DVec3, World};

#[test]
fn gaussian_spreads_as_analytic_and_gas_is_conserved() {
    let r = 0.005;
    let size = DVec3::splat(0.2);
    let mut p = common::column(r, size, common::dfsph(), 2);
    // A block of liquid at rest in zero gravity, no walls: only diffusion moves the gas.
    p.gravity = DVec3::ZERO;
    p.solids.clear();
    p.domain_min = DVec3::splat(-0.1);
    p.domain_max = DVec3::splat(0.3);
    let d = 8e-5; // m^2/s
    p.liquid.gas_diffusivity = d;
    let mut w = World::new(p).unwrap();
    let c = DVec3::splat(0.1);
    let s0 = 0.02; // initial standard deviation [m], 4 particle spacings
    for i in 0..w.n_liquid() {
        let q = (w.liquid().x[i] - c).length_squared();
        w.liquid_mut().gas[i] = 0.15 * (-q / (2.0 * s0 * s0)).exp();
    }
    let total0 = w.gas_dissolved();
    let variance = |w: &World| -> f64 {
        let (mut m0, mut m2) = (0.0, 0.0);
        for i in 0..w.n_liquid() {
            let g = w.liquid().gas[i];
            m0 += g;
            m2 += g * (w.liquid().x[i] - c).length_squared();
        }
        m2 / (3.0 * m0)
    };
    let v0 = variance(&w);
    let t_end = 0.5;
    while w.time() < t_end - 1e-12 {
        w.step(t_end - w.time()).unwrap();
    }
    let v1 = variance(&w);
    let grown = v1 - v0;
    let expected = 2.0 * d * t_end;
    let drift = w.liquid().v.iter().map(|v| v.length()).fold(0.0, f64::max);
    println!("variance {v0:.4e} -> {v1:.4e}: grew {grown:.4e}, analytic {expected:.4e}; max speed {drift:.2e}");
    assert!(drift < 1e-3, "the liquid should stay at rest");
    assert!(
        (grown - expected).abs() < 0.05 * expected,
        "spreading {grown} vs analytic {expected}"
    );
    let total1 = w.gas_dissolved();
    let rel = (total1 - total0).abs() / total0;
    println!("total gas {total0:.12e} -> {total1:.12e} (relative change {rel:.1e})");
    assert!(rel < 1e-12, "gas not conserved: {rel}");
    // The whole field against the analytic solution
    // G(x, t) = G0 (s0^2 / s^2)^(3/2) exp(-|x - c|^2 / (2 s^2)), s^2 = s0^2 + 2 D t.
    let s2 = s0 * s0 + expected;
    let (mut err2, mut ref2) = (0.0, 0.0);
    for i in 0..w.n_liquid() {
        let q = (w.liquid().x[i] - c).length_squared();
        let exact = 0.15 * (s0 * s0 / s2).powf(1.5) * (-q / (2.0 * s2)).exp();
        err2 += (w.liquid().gas[i] - exact).powi(2);
        ref2 += exact * exact;
    }
    let rms = (err2 / ref2).sqrt();
    println!("field RMS error against the analytic solution {rms:.4}");
    assert!(rms < 0.02, "field error {rms}");
}

#[test]
fn uniform_gas_stays_uniform() {
    // Eq. (8) as printed (G_a instead of G_a - G_b) would make a uniform concentration decay.
    let mut p = common::column(0.005, DVec3::new(0.1, 0.1, 0.1), common::dfsph(), 1);
    p.gravity = DVec3::ZERO;
    p.liquid.gas_diffusivity = 1e-4;
    p.fluid_blocks[0].gas = 0.15;
    let mut w = World::new(p).unwrap();
    for _ in 0..20 {
        w.step(1.0).unwrap();
    }
    let (lo, hi) = w
        .liquid()
        .gas
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), &g| (a.min(g), b.max(g)));
    assert!(
        (lo - 0.15).abs() < 1e-12 && (hi - 0.15).abs() < 1e-12,
        "{lo} {hi}"
    );
}

/// Degassing: the free surface gives its excess gas to the air at the set rate; the liquid
/// inside keeps its gas (no diffusion here), and the gas budget closes.
#[test]
fn free_surface_degasses_at_its_rate_and_the_inside_keeps_its_gas() {
    let r = 0.005;
    let size = DVec3::new(0.1, 0.1, 0.1);
    let mut p = common::column(r, size, common::dfsph(), 2);
    let (g0, sat, k) = (0.2, 0.05, 2.0);
    p.fluid_blocks[0].gas = g0;
    p.liquid.gas_saturation = sat;
    p.liquid.degassing_rate = k;
    let mut w = World::new(p).unwrap();
    // Inside: 5 cm below the surface and 2 cm from every wall. (Along the tank's concave edges
    // the walls' boundary volume is 1-2 % short, rho~ < 0.99 there, and up to 4 % of the excess
    // goes in 0.5 s: a known limit of the wall model, docs/design/carbonation.md.)
    let inside =
        |x: DVec3| x.z < 0.05 && x.z > 0.02 && x.x > 0.02 && x.x < 0.08 && x.y > 0.02 && x.y < 0.08;
    let ids_deep: Vec<u64> = (0..w.n_liquid())
        .filter(|&i| inside(w.liquid().x[i]))
        .map(|i| w.liquid().id[i])
        .collect();
    let t = 0.5;
    while w.time() < t - 1e-12 {
        w.step(t - w.time()).unwrap();
    }
    let mut deep_lost: f64 = 0.0;
    let mut top_excess = Vec::new();
    for i in 0..w.n_liquid() {
        if ids_deep.binary_search(&w.liquid().id[i]).is_ok() {
            deep_lost = deep_lost.max((g0 - w.liquid().gas[i]) / (g0 - sat));
        }
        if w.liquid().x[i].z > 0.1 - 2.0 * r {
            top_excess.push((w.liquid().gas[i] - sat) / (g0 - sat));
        }
    }
    let mean_top = top_excess.iter().sum::<f64>() / top_excess.len() as f64;
    let full_rate = (-k * t).exp();
    eprintln!("top layer excess left {mean_top:.3} (all at the full rate: {full_rate:.3}); most a deep particle lost: {deep_lost:.2e}");
    // Not exactly zero: this coarse column (10 particles across) settles with currents of up
    // to 0.2 m/s, and a deep particle's rho~ dips below 0.99 for a few steps now and then
    // (0.987-0.998 measured over the 0.5 s, depending on rounding), which degasses it a
    // little. A deep particle losing gas like the surface (a third to a half here) would fail.
    assert!(
        deep_lost < 1e-2,
        "particles inside the liquid lost {deep_lost} of their excess"
    );
    assert!(
        mean_top >= full_rate - 1e-12 && mean_top < 0.8,
        "top layer kept {mean_top} of its excess"
    );
    let c = &w.counters();
    let budget = w.gas_dissolved() + c.gas_released + c.gas_removed - c.gas_initial;
    assert!(budget.abs() < 1e-12 * c.gas_initial, "budget {budget}");
    assert!(c.gas_degassed > 0.0);
}
