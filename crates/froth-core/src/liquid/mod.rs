//! The SPH liquid: particle store, rest volume, and the per-particle kernels of each stage.
//!
//! Notation used throughout: densities are normalised by the rest density, rho~ = rho / rho0;
//! V0 is the rest volume of a liquid particle and Psi_i the boundary volume the solids add at
//! particle i (`solids::volume`). Pressure enters as p^ = rho0 p / rho^2 (units m^2/s^2), so the
//! symmetric SPH pressure acceleration reads
//!   a_i = -sum_j V0 (p^_i + p^_j) grad W_ij - p^_i grad Psi_i,
//! the gradient of the discrete energy sum_i m_i e(rho_i) (so a pressure solve is an orthogonal
//! projection and cannot add kinetic energy). A wall term with mirrored pressure (2 p^_i) was
//! tried and pumps energy into a liquid at rest; the wall potential is calibrated instead so that
//! this energy-consistent form is at rest one radius from a wall (see `solids::volume`).

pub mod dfsph;
pub mod forces;
pub mod gas;
pub mod wcsph;

use crate::kernel::Kernel;
use crate::solids::{Contact, Solids};
use froth_nsearch::NeighborList;
use glam::DVec3;
use rayon::prelude::*;

crate::particle_store! {
    /// Liquid particles: the state that survives from one step to the next.
    pub struct LiquidParticles {
        /// Stable id, unique over the run.
        pub id: u64,
        pub x: glam::DVec3,
        pub v: glam::DVec3,
        /// Accumulated constant-density pressure p^ (DFSPH warm start; WCSPH: last EOS value).
        pub p_density: f64,
        /// Accumulated divergence-free pressure p^ (DFSPH warm start).
        pub p_divergence: f64,
        /// 1 + index of the emitter still guiding this particle, 0 when free.
        pub guide: u8,
        /// Dissolved gas: volume of gas (at 1 atm) per unit volume of liquid, so Table 1's
        /// "initial gas fraction 0.15" is 0.15 here. The gas a particle holds is gas * V0.
        pub gas: f64,
    }
}

/// Per-step values, recomputed every step (not permuted with the store, only resized).
#[derive(Clone, Debug, Default)]
pub struct Scratch {
    /// rho~, normalised density.
    pub density: Vec<f64>,
    /// DFSPH factor alpha_i = 1 / (|sum V grad W|^2 + sum |V0 grad W_ij|^2)  [m^2].
    pub alpha: Vec<f64>,
    /// Number of neighbours (liquid, plus the lattice-equivalent count of the solids).
    pub n_neighbors: Vec<u32>,
    pub accel: Vec<DVec3>,
    pub v_star: Vec<DVec3>,
    pub residual: Vec<f64>,
    /// Surface normals for surface tension.
    pub normal: Vec<DVec3>,
}

impl Scratch {
    pub fn resize(&mut self, n: usize) {
        self.density.resize(n, 1.0);
        self.alpha.resize(n, 0.0);
        self.n_neighbors.resize(n, 0);
        self.accel.resize(n, DVec3::ZERO);
        self.v_star.resize(n, DVec3::ZERO);
        self.residual.resize(n, 0.0);
        self.normal.resize(n, DVec3::ZERO);
    }
}

/// Read-only view of everything a per-particle kernel needs.
pub struct Ctx<'a> {
    pub kernel: &'a Kernel,
    pub x: &'a [DVec3],
    pub fluid_nb: &'a NeighborList,
    /// V0 grad W_ij for every neighbour pair, in the order of `fluid_nb.index` (f32: a gradient
    /// is needed to about 1e-6, and this halves the memory traffic of the solver passes).
    pub grad: &'a [[f32; 3]],
    pub solids: &'a Solids,
    pub contact: &'a [Contact],
    /// Rest volume V0 of a liquid particle [m^3].
    pub volume: f64,
    /// Neighbours of a particle inside a full lattice (to count solids as neighbours).
    pub full_neighbors: f64,
}

/// Rest volume of a particle on a cubic lattice of `spacing`: V0 = 1 / sum_lattice W, so that a
/// filled lattice is exactly at rest density (no start-up shock in the hydrostatic test).
pub fn lattice_volume(kernel: &Kernel, spacing: f64) -> f64 {
    let n = (kernel.support() / spacing).ceil() as i64 + 1;
    let mut sum = 0.0;
    for i in -n..=n {
        for j in -n..=n {
            for k in -n..=n {
                let r = spacing * ((i * i + j * j + k * k) as f64).sqrt();
                sum += kernel.w(r);
            }
        }
    }
    1.0 / sum
}

/// Number of lattice neighbours within the kernel support (self excluded).
pub fn lattice_neighbors(kernel: &Kernel, spacing: f64) -> f64 {
    let n = (kernel.support() / spacing).ceil() as i64 + 1;
    let mut c = 0;
    for i in -n..=n {
        for j in -n..=n {
            for k in -n..=n {
                let r = spacing * ((i * i + j * j + k * k) as f64).sqrt();
                if r > 0.0 && r < kernel.support() {
                    c += 1;
                }
            }
        }
    }
    c as f64
}

/// Fills `grad` with V0 grad W_ij for every pair of `nb` (rows in the order of the list).
pub fn pair_gradients(
    kernel: &Kernel,
    x: &[DVec3],
    nb: &NeighborList,
    volume: f64,
    grad: &mut Vec<[f32; 3]>,
) {
    grad.resize(nb.total(), [0.0; 3]);
    let n = nb.len();
    let mut rows: Vec<&mut [[f32; 3]]> = Vec::with_capacity(n);
    let mut rest: &mut [[f32; 3]] = grad;
    for i in 0..n {
        let len = (nb.start[i + 1] - nb.start[i]) as usize;
        let (row, tail) = std::mem::take(&mut rest).split_at_mut(len);
        rows.push(row);
        rest = tail;
    }
    rows.into_par_iter().enumerate().for_each(|(i, row)| {
        let xi = x[i];
        for (slot, &j) in row.iter_mut().zip(nb.of(i)) {
            let g = kernel.grad(xi - x[j as usize]) * volume;
            *slot = [g.x as f32, g.y as f32, g.z as f32];
        }
    });
}

#[inline(always)]
pub fn g3(g: &[f32; 3]) -> DVec3 {
    DVec3::new(g[0] as f64, g[1] as f64, g[2] as f64)
}

/// The neighbours of `i` with their V0 grad W_ij.
#[inline(always)]
pub fn pairs<'a>(ctx: &'a Ctx, i: usize) -> impl Iterator<Item = (usize, DVec3)> + 'a {
    let a = ctx.fluid_nb.start[i] as usize;
    let b = ctx.fluid_nb.start[i + 1] as usize;
    ctx.fluid_nb.index[a..b]
        .iter()
        .zip(&ctx.grad[a..b])
        .map(|(&j, g)| (j as usize, g3(g)))
}

/// What the solids contribute at every particle (call after the solids moved).
pub fn compute_contacts(x: &[DVec3], solids: &Solids, contact: &mut [Contact]) {
    contact
        .par_iter_mut()
        .zip(x.par_iter())
        .for_each(|(c, &xi)| *c = solids.contact(xi));
}

/// rho~_i = V0 (W(0) + sum_j W_ij) + Psi_i, and the DFSPH factor alpha_i.
pub fn density_and_factor(ctx: &Ctx, density: &mut [f64], alpha: &mut [f64], n_nb: &mut [u32]) {
    let k = ctx.kernel;
    let h2 = k.support() * k.support();
    density
        .par_iter_mut()
        .zip(alpha.par_iter_mut())
        .zip(n_nb.par_iter_mut())
        .enumerate()
        .for_each(|(i, ((rho, a), nn))| {
            let xi = ctx.x[i];
            let mut sum_w = k.w_zero();
            let mut grad_sum = DVec3::ZERO;
            let mut sq_sum = 0.0;
            let fnb = ctx.fluid_nb.of(i);
            for (j, g) in pairs(ctx, i) {
                sum_w += k.w((xi - ctx.x[j]).length());
                grad_sum += g;
                sq_sum += g.length_squared();
            }
            let c = &ctx.contact[i];
            // Diagonal of the pressure system: d rho~*_i / d p^_i = -dt^2 (|G_f + G_b|^2 + sum_j |V0 grad W_ij|^2).
            let g_all = grad_sum + c.grad;
            *rho = ctx.volume * sum_w + c.psi;
            let denom = g_all.length_squared() + sq_sum;
            *a = if denom > 1e-9 / h2 { 1.0 / denom } else { 0.0 };
            *nn = fnb.len() as u32 + (c.psi * ctx.full_neighbors).round() as u32;
        });
}

/// Rate of change of rho~ from the velocities:
/// sum_j V0 (v_i - v_j).grad W_ij + (v_i - v_solid).grad Psi_i.
#[inline]
pub fn density_rate(ctx: &Ctx, v: &[DVec3], i: usize) -> f64 {
    density_rate_linear(ctx, v, i) - ctx.contact[i].v_dot_grad
}

/// The part of `density_rate` that is linear in the velocities (solids held still).
#[inline]
pub fn density_rate_linear(ctx: &Ctx, v: &[DVec3], i: usize) -> f64 {
    let vi = v[i];
    let mut d = 0.0;
    for (j, g) in pairs(ctx, i) {
        d += (vi - v[j]).dot(g);
    }
    d + vi.dot(ctx.contact[i].grad)
}

/// Velocity change over `dt` caused by the pressure field `p` (p^ form):
/// dv_i = -dt (sum_j V0 (p_i + p_j) grad W_ij + p_i grad Psi_i).
#[inline]
pub fn pressure_dv(ctx: &Ctx, p: &[f64], dt: f64, i: usize) -> DVec3 {
    let pi = p[i];
    let mut a = DVec3::ZERO;
    for (j, g) in pairs(ctx, i) {
        a += g * (pi + p[j]);
    }
    a += ctx.contact[i].grad * pi;
    -dt * a
}

/// Physical pressure [Pa] from the p^ form: p = p^ rho^2 / rho0 = p^ rho0 rho~^2.
pub fn physical_pressure(p_hat: f64, density_norm: f64, rest_density: f64) -> f64 {
    p_hat * rest_density * density_norm * density_norm
}
