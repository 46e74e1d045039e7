//! Two-way coupling: the drag's reaction on the liquid (section 3.2 leaves it out, "the
//! coupling of the gas phase back to liquid phase ... is relatively straight forward").
//!
//! Each bubble's liquid impulse J over the step (the momentum the drag gave it) is taken from
//! the liquid it sampled at the step's start, its consumer neighbours, in proportion to their
//! kernel weights: sum_b m_p dv_b = -J, so momentum is conserved to rounding.

use crate::transfer::{self, Sample};
use glam::DVec3;

/// Gives the reaction of every bubble's `impulse` to the liquid velocities `v`. `samples` are
/// the bubbles' samples; bubble i is consumer `first + i` of `lq`; `m_p` a particle's mass.
pub fn give_back(
    lq: &transfer::Liquid,
    v: &mut [DVec3],
    impulse: &[DVec3],
    samples: &[Sample],
    first: usize,
    m_p: f64,
) {
    for (i, (&j, s)) in impulse.iter().zip(samples).enumerate() {
        let wsum = s.shepard;
        if j == DVec3::ZERO || wsum <= 0.0 {
            continue;
        }
        lq.each(first + i, |b, w| v[b] -= j * (w / (wsum * m_p)));
    }
}
