//! The resolution of the liquid: particle radius and spacing, the kernel, the rest volume V0 of
//! a particle and the neighbour count of a full lattice. Made once per world (`World::new`) and
//! shared by the liquid, the solids' boundary volumes and the gas consumers.

use crate::kernel::{Kernel, KernelKind};

#[derive(Clone, Copy, Debug)]
pub struct Resolution {
    pub particle_radius: f64,
    /// Particle spacing, 2 r.
    pub spacing: f64,
    pub kernel: Kernel,
    /// Rest volume V0 of a liquid particle [m^3]; its mass is the rest density times this.
    pub volume: f64,
    /// Neighbours of a particle inside a full lattice (self excluded), to count solids as
    /// neighbours.
    pub full_neighbors: f64,
}

impl Resolution {
    /// Particles of radius `r` with a kernel of support `support_factor` r.
    pub fn new(kind: KernelKind, r: f64, support_factor: f64) -> Self {
        let kernel = Kernel::new(kind, support_factor * r);
        let spacing = 2.0 * r;
        Resolution {
            particle_radius: r,
            spacing,
            kernel,
            volume: lattice_volume(&kernel, spacing),
            full_neighbors: lattice_neighbors(&kernel, spacing),
        }
    }

    /// The kernel's support radius [m].
    pub fn support(&self) -> f64 {
        self.kernel.support()
    }
}

/// Rest volume of a particle on a cubic lattice of `spacing`: V0 = 1 / sum_lattice W, so that a
/// filled lattice is exactly at rest density (no start-up shock in the hydrostatic test).
fn lattice_volume(kernel: &Kernel, spacing: f64) -> f64 {
    let mut sum = 0.0;
    lattice(kernel, spacing, |r| sum += kernel.w(r));
    1.0 / sum
}

/// Number of lattice neighbours within the kernel support (self excluded).
fn lattice_neighbors(kernel: &Kernel, spacing: f64) -> f64 {
    let mut c = 0;
    lattice(kernel, spacing, |r| {
        if r > 0.0 && r < kernel.support() {
            c += 1;
        }
    });
    c as f64
}

/// Calls `f(distance)` for every lattice point within a cube that covers the support.
fn lattice(kernel: &Kernel, spacing: f64, mut f: impl FnMut(f64)) {
    let n = (kernel.support() / spacing).ceil() as i64 + 1;
    for i in -n..=n {
        for j in -n..=n {
            for k in -n..=n {
                f(spacing * ((i * i + j * j + k * k) as f64).sqrt());
            }
        }
    }
}
