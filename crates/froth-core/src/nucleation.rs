//! Nucleation sites on solid surfaces (section 3.4).
//!
//! Density. Table 1 gives "5 per cm^3" for a quantity that lives on a surface (defects of the
//! glass). froth counts sites per unit area of solid surface, `site_density` [1/m^2]; the
//! paper's 5 is used as 5 per cm^2 (the per-volume figure of a wall layer 1 cm deep, which is
//! the only reading that gives a count without a second length). The shipped 0.75 L mug then
//! has 4,789 sites, about 2,100 of them on its inside.
//!
//! Placement: uniform on the surface, seeded. Candidate points fill the cells of a grid over
//! each body that the surface crosses, at a density of site_density / delta per volume; those
//! within delta/2 of the surface are projected onto it, which is a uniform surface density for
//! any shape (boxes, tanks, glasses, meshes) without a parametrisation of its surface. Sites are
//! stored in the body's frame, so sites on a moving body move with it. Sites on surfaces the
//! liquid never reaches (the outside of a glass) stay idle.
//!
//! Collection: a site gathers the excess dissolved gas of the liquid next to it at the rate
//! diffusion brings it to a germ of the critical radius R on a wall, the flux to a hemisphere:
//!   Q = 2 pi R D (G - G_sat),
//! G the Shepard-interpolated concentration at the site. When it holds (4/3) pi R^3 it releases
//! a bubble of radius R, touching the wall, and draws the next R uniformly in
//! [min_radius, max_radius]. The rate rises linearly with D and with the supersaturation, and
//! a depleted liquid slows the stream of bubbles, as the paper describes. The gas comes out of
//! the liquid through `transfer` (the sink N_a).

use crate::params::NucleationParams;
use crate::random::{self, stream};
use crate::solids::{Shape, Solids};
use glam::DVec3;

crate::particle_store! {
    /// Nucleation sites, in the frames of their bodies.
    pub struct Sites, row Site {
        /// Index of the body (solid) carrying the site.
        body: u32 = "1";
        /// Position on the body's surface, in its frame.
        local_x: glam::DVec3 = "m";
        /// Outward normal of the surface there, in the body's frame.
        local_normal: glam::DVec3 = "1";
        /// Gas collected towards the next bubble.
        collected: f64 = "m^3";
        /// Radius of the next bubble.
        critical_radius: f64 = "m";
        /// Bubbles released so far (numbers the draws of the next radius).
        released: u64 = "1";
    }
}

/// Draws the critical radius of site `k`'s `n`-th bubble.
pub fn critical_radius(p: &NucleationParams, seed: u64, site: u64, n: u64) -> f64 {
    let u = random::uniform(seed, stream::SITE_RADIUS, site, n, 0);
    p.min_radius + u * (p.max_radius - p.min_radius)
}

/// Places the sites on the solids named in `p` (all when empty), within the domain.
pub fn place(
    p: &NucleationParams,
    solids: &Solids,
    shapes: &[(String, Shape)],
    seed: u64,
    domain: (DVec3, DVec3),
    cell_hint: f64,
) -> Sites {
    let mut sites = Sites::default();
    if p.site_density <= 0.0 {
        return sites;
    }
    for (k, (name, shape)) in shapes.iter().enumerate() {
        if !p.solids.is_empty() && !p.solids.iter().any(|s| s == name) {
            continue;
        }
        let (lo, hi) = shape.local_bounds();
        // Cells about the kernel support, at most 256 per axis, over the bounds padded by a
        // cell so the shell around a face on the bounds is sampled on both sides.
        let c = cell_hint.max((hi - lo).max_element() / 256.0);
        let delta = 0.05 * c;
        let (lo, hi) = (lo - DVec3::splat(c), hi + DVec3::splat(c));
        let ext = hi - lo;
        let per_cell = p.site_density / delta * c * c * c;
        let dims = ((ext / c).ceil().max(DVec3::ONE)).as_uvec3();
        let half_diag = 0.5 * c * 3f64.sqrt();
        let mut cell_index = 0u64;
        for iz in 0..dims.z {
            for iy in 0..dims.y {
                for ix in 0..dims.x {
                    cell_index += 1;
                    let corner = lo + DVec3::new(ix as f64, iy as f64, iz as f64) * c;
                    let (phi, _) = solids.local_distance(k, corner + DVec3::splat(0.5 * c));
                    if phi.abs() > half_diag + delta {
                        continue;
                    }
                    let cell_seed =
                        random::bits(seed, stream::SITE_PLACEMENT, k as u64, cell_index);
                    let count = (per_cell + random::uniform(cell_seed, 0, 0, 0, 0)).floor() as u64;
                    for m in 0..count {
                        let u = DVec3::new(
                            random::uniform(cell_seed, 1, m, 0, 0),
                            random::uniform(cell_seed, 1, m, 1, 0),
                            random::uniform(cell_seed, 1, m, 2, 0),
                        );
                        let xl = corner + u * c;
                        let (phi, n) = solids.local_distance(k, xl);
                        if phi.abs() >= 0.5 * delta {
                            continue;
                        }
                        let on = xl - n * phi;
                        // Only points on the true surface: a tank's walls are a union of slabs
                        // whose shared faces are not surfaces (a step off them along their
                        // normal is still inside the solid).
                        if solids.local_distance(k, on + n * (0.01 * delta)).0 <= 0.0 {
                            continue;
                        }
                        let (xw, _) = solids.to_world(k, on, n);
                        if xw.cmplt(domain.0).any() || xw.cmpgt(domain.1).any() {
                            continue;
                        }
                        let idx = sites.len() as u64;
                        sites.push(Site {
                            body: k as u32,
                            local_x: on,
                            local_normal: n,
                            critical_radius: critical_radius(p, seed, idx, 0),
                            ..Default::default()
                        });
                    }
                }
            }
        }
    }
    sites
}

/// Rate [m^3/s] at which a site of critical radius `r` collects gas from liquid of excess
/// concentration `excess` with diffusivity `d`: the flux to a hemisphere, 2 pi r D excess.
#[inline]
pub fn collection_rate(r: f64, d: f64, excess: f64) -> f64 {
    2.0 * std::f64::consts::PI * r * d * excess.max(0.0)
}
