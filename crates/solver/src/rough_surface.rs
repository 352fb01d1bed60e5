//! Grit-blasted surfaces as a solid region: a height field (seeded Gaussian random field
//! scaled to a target Ra, or a measured map) minus undercut pockets (ellipsoids just below
//! the surface that open to it, so their rims overhang).
//!
//! The region is described by phi(x) = max(phi_h, -phi_1, ..., -phi_n), negative in the
//! solid: phi_h = (z - h(x, y)) / sqrt(1 + |grad h|^2) (the first-order distance to the
//! height field) and phi_k = (q_k - 1) min(semi-axes) with q_k the ellipsoid's normalised
//! radius (exact for spheres, negative inside the pocket). Walls take the solid lattice
//! points within `layers` spacings of the surface (-phi < layers s), substrates every solid
//! lattice point above their bottom. The random field is white noise on a periodic grid of
//! spacing l / 4 convolved with exp(-2 r^2 / l^2), whose autocorrelation is exp(-r^2 / l^2)
//! (l the correlation length); it depends only on the seed and the extent, never on the
//! particle radius, so every level samples the same surface.

use crate::Vec3;
use crate::rng::SplitMix64;
use crate::sampling::HeightField;

/// One undercut pocket: an axis-aligned ellipsoid cut out of the solid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pocket {
    /// Centre \[m\].
    pub centre: Vec3,
    /// Semi-axes \[m\] (each > 0).
    pub semi_axes: Vec3,
}

/// A rough solid surface: the solid lies below the height field and outside every pocket.
#[derive(Clone, Debug)]
pub struct RoughSurface {
    /// The surface z = h(x, y).
    pub field: HeightField,
    /// Undercut pockets.
    pub pockets: Vec<Pocket>,
    /// Lower (x, y) corner of the extent that is sampled \[m\].
    pub min: [f64; 2],
    /// Upper (x, y) corner \[m\].
    pub max: [f64; 2],
}

/// A standard normal number for node (i, j) of seed `seed` (Box-Muller on two hashes).
fn node_normal(seed: u64, i: i64, j: i64) -> f64 {
    let mut r = SplitMix64(
        seed ^ (i as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15)
            ^ (j as u64).wrapping_mul(0xc2b2_ae3d_27d4_eb4f),
    );
    r.next_u64();
    r.normal()
}

/// A seeded Gaussian random surface over [min, max] (x, y).
#[derive(Clone, Copy, Debug)]
pub struct GaussianSpec {
    /// Lower (x, y) corner \[m\].
    pub min: [f64; 2],
    /// Upper (x, y) corner \[m\].
    pub max: [f64; 2],
    /// Mean height \[m\].
    pub mean_z: f64,
    /// Arithmetic mean deviation of the heights from their mean \[m\] (> 0).
    pub ra: f64,
    /// Correlation length l of the autocorrelation exp(-r^2 / l^2) \[m\] (> 0).
    pub correlation_length: f64,
    /// Seed of the white noise.
    pub seed: u64,
}

/// Undercut pockets placed at seeded random positions.
#[derive(Clone, Copy, Debug)]
pub struct UndercutSpec {
    /// Pockets per unit area [1/m^2].
    pub per_area: f64,
    /// Semi-axes (x, y, z) \[m\].
    pub semi_axes: Vec3,
    /// Depth of each pocket's centre below the local surface \[m\] (below the z semi-axis,
    /// so the pocket opens to the surface).
    pub depth: f64,
    /// Seed of the positions.
    pub seed: u64,
}

/// Periodic 1D convolution of each row (stride 1) or column (stride n) with `taps`.
fn convolve(v: &[f64], nx: usize, ny: usize, taps: &[f64], along_x: bool) -> Vec<f64> {
    let half = (taps.len() / 2) as isize;
    let mut out = vec![0.0; v.len()];
    for j in 0..ny {
        for i in 0..nx {
            let mut acc = 0.0;
            for (t, &w) in taps.iter().enumerate() {
                let o = t as isize - half;
                let (ii, jj) = if along_x {
                    ((i as isize + o).rem_euclid(nx as isize) as usize, j)
                } else {
                    (i, (j as isize + o).rem_euclid(ny as isize) as usize)
                };
                acc += w * v[jj * nx + ii];
            }
            out[j * nx + i] = acc;
        }
    }
    out
}

/// Ra of a height field \[m\]: the mean |z - mean| over its nodes, about the mean plane of
/// the whole field (a profilometer trace much longer than the correlation length has that
/// plane as its mean line; 224 um profiles about their own means would lose about 7 % of
/// it to the fluctuation of their means).
pub fn mean_plane_ra(field: &HeightField) -> f64 {
    let all: Vec<f64> = field.heights.iter().flatten().copied().collect();
    let mean = all.iter().sum::<f64>() / all.len() as f64;
    all.iter().map(|z| (z - mean).abs()).sum::<f64>() / all.len() as f64
}

impl RoughSurface {
    /// The Gaussian random surface of `spec` (no pockets). The white noise lives on the
    /// global grid of nodes (i, j) l / 4 (hashed from the seed and the node), so a surface
    /// depends only on the seed and the position: two extents share their overlap. It is
    /// scaled by its expected value, Ra = sigma sqrt(2 / pi) of a Gaussian field with the
    /// filter's sigma, so the Ra of what comes out is measured, not imposed.
    pub fn gaussian(spec: &GaussianSpec) -> Self {
        let dx = 0.25 * spec.correlation_length;
        // exp(-2 r^2 / l^2) = exp(-r^2 / (2 sigma^2)) with sigma = l / 2 = 2 nodes; 3 sigma.
        let taps: Vec<f64> = (-6..=6)
            .map(|t: i32| (-0.125 * (t * t) as f64).exp())
            .collect();
        let sigma = taps.iter().map(|w| w * w).sum::<f64>();
        let scale = spec.ra / (sigma * (2.0 / std::f64::consts::PI).sqrt());
        let first = [0, 1].map(|k| (spec.min[k] / dx).floor() as i64);
        let last = [0, 1].map(|k| (spec.max[k] / dx).ceil() as i64);
        let n = [0, 1].map(|k| (last[k] - first[k] + 1).max(2) as usize);
        let m = 6usize; // filter half-width
        let (wx, wy) = (n[0] + 2 * m, n[1] + 2 * m);
        let white: Vec<f64> = (0..wy)
            .flat_map(|j| (0..wx).map(move |i| (i, j)))
            .map(|(i, j)| {
                let gi = first[0] + i as i64 - m as i64;
                let gj = first[1] + j as i64 - m as i64;
                node_normal(spec.seed, gi, gj)
            })
            .collect();
        let v = convolve(&white, wx, wy, &taps, true);
        let v = convolve(&v, wx, wy, &taps, false);
        // Away from the margin the periodic wrap of `convolve` never reaches.
        let heights = (0..n[1])
            .map(|j| {
                (0..n[0])
                    .map(|i| spec.mean_z + scale * v[(j + m) * wx + i + m])
                    .collect()
            })
            .collect();
        Self {
            field: HeightField {
                origin: [first[0] as f64 * dx, first[1] as f64 * dx],
                spacing: [dx, dx],
                heights,
            },
            pockets: Vec::new(),
            min: spec.min,
            max: spec.max,
        }
    }

    /// A surface with no pockets from a height field, over the field's extent.
    pub fn from_field(field: HeightField) -> Self {
        let (min, max) = (field.origin, field.max());
        Self {
            field,
            pockets: Vec::new(),
            min,
            max,
        }
    }

    /// How many pockets [`RoughSurface::with_undercuts`] adds for `per_area` [1/m^2]:
    /// per_area times the field's area, rounded (as a float, so that a caller can bound it
    /// before anything is allocated).
    pub fn pocket_count(&self, per_area: f64) -> f64 {
        let (lo, hi) = (self.min, self.max);
        (per_area * (hi[0] - lo[0]) * (hi[1] - lo[1])).round()
    }

    /// Adds [`RoughSurface::pocket_count`] pockets at seeded positions, each centred `depth`
    /// below the surface there, kept a semi-axis inside the field's extent.
    pub fn with_undercuts(mut self, spec: &UndercutSpec) -> Self {
        let count = self.pocket_count(spec.per_area) as usize;
        let (lo, hi) = (self.min, self.max);
        let mut rng = SplitMix64(spec.seed ^ 0x5eed_0fc0_ffee);
        let a = spec.semi_axes;
        for _ in 0..count {
            let x = lo[0] + a.x + (hi[0] - lo[0] - 2.0 * a.x).max(0.0) * rng.open_unit();
            let y = lo[1] + a.y + (hi[1] - lo[1] - 2.0 * a.y).max(0.0) * rng.open_unit();
            let z = self.field.height(x, y) - spec.depth;
            self.pockets.push(Pocket {
                centre: Vec3::new(x, y, z),
                semi_axes: a,
            });
        }
        self
    }

    /// Signed distance to the surface \[m\], negative in the solid: the distance to the
    /// height field's surface ([`crate::height_distance::distance`], exact where it is at
    /// most `cap`, of larger magnitude beyond), raised inside the pockets.
    pub fn phi(&self, x: &Vec3, cap: f64) -> f64 {
        let f = &self.field;
        let vertical = x.z - f.height(x.x, x.y);
        let mut phi = crate::height_distance::distance(f, x, cap).copysign(vertical);
        for p in &self.pockets {
            let d = x - p.centre;
            let a = p.semi_axes;
            // The pocket raises phi only where q < 1 - phi / min(a), and q >= |d_k| / a_k.
            let lim = 1.0 - phi / a.min();
            if (d.x / a.x).abs() >= lim || (d.y / a.y).abs() >= lim || (d.z / a.z).abs() >= lim {
                continue;
            }
            let q = d.component_div(&a).norm();
            phi = phi.max(-(q - 1.0) * a.min());
        }
        phi
    }

    /// Whether x lies in the solid.
    pub fn solid(&self, x: &Vec3) -> bool {
        self.phi(x, 0.0) < 0.0
    }

    /// Unit normal of the surface through x, pointing out of the solid (central differences
    /// of phi with step `e`, phi exact within `cap`).
    pub fn normal(&self, x: &Vec3, e: f64, cap: f64) -> Vec3 {
        let phi = |y: Vec3| self.phi(&y, cap);
        let g = Vec3::new(
            phi(x + Vec3::x() * e) - phi(x - Vec3::x() * e),
            phi(x + Vec3::y() * e) - phi(x - Vec3::y() * e),
            phi(x + Vec3::z() * e) - phi(x - Vec3::z() * e),
        );
        let n = g.norm();
        if n > 0.0 { g / n } else { Vec3::z() }
    }

    /// Lowest and highest node height \[m\] (over the field, which covers the extent).
    pub fn height_range(&self) -> (f64, f64) {
        let h = self.field.heights.iter().flatten();
        h.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &z| {
            (lo.min(z), hi.max(z))
        })
    }

    /// Solid points of the lattice of spacing s with cell centres at min + (i + 1/2) s
    /// laterally and mean_z + (k + 1/2) s vertically, over the field's extent: those with
    /// -phi < `thickness` (walls: layers * s) and z above `bottom` (substrates).
    pub fn sample(&self, s: f64, mean_z: f64, thickness: f64, bottom: f64) -> Vec<Vec3> {
        let (lo, hi) = (self.min, self.max);
        let n = [0, 1].map(|k| ((hi[k] - lo[k]) / s + 1e-6).floor().max(1.0) as usize);
        let (zmin, zmax) = self.height_range();
        let k_lo = ((bottom.max(zmin - thickness) - mean_z) / s - 0.5).floor() as i64;
        let k_hi = ((zmax - mean_z) / s).ceil() as i64;
        let mut out = Vec::new();
        for k in k_lo..=k_hi {
            let z = mean_z + (k as f64 + 0.5) * s;
            if z < bottom {
                continue;
            }
            for j in 0..n[1] {
                for i in 0..n[0] {
                    let x = Vec3::new(
                        lo[0] + (i as f64 + 0.5) * s,
                        lo[1] + (j as f64 + 0.5) * s,
                        z,
                    );
                    let phi = self.phi(&x, thickness);
                    if phi < 0.0 && -phi < thickness {
                        out.push(x);
                    }
                }
            }
        }
        out
    }
}

impl RoughSurface {
    /// Ra of the height field over the extent, sampled at the lattice columns (spacing s).
    pub fn ra(&self, s: f64) -> f64 {
        self.column_ra(s, None)
    }

    /// Ra \[m\] as the particle lattice of spacing s (vertical cell centres at mean_z +
    /// (k + 1/2) s) resolves it: per lattice column, the top of the highest cell below h, i.e.
    /// h rounded down to the cell faces mean_z + k s (pockets left out: a profilometer does
    /// not see under overhangs).
    pub fn sampled_ra(&self, s: f64, mean_z: f64) -> f64 {
        self.column_ra(s, Some(mean_z))
    }

    fn column_ra(&self, s: f64, quantise: Option<f64>) -> f64 {
        let (lo, hi) = (self.min, self.max);
        let n = [0, 1].map(|k| ((hi[k] - lo[k]) / s + 1e-6).floor().max(1.0) as usize);
        let heights = (0..n[1])
            .map(|j| {
                (0..n[0])
                    .map(|i| {
                        let x = lo[0] + (i as f64 + 0.5) * s;
                        let h = self.field.height(x, lo[1] + (j as f64 + 0.5) * s);
                        match quantise {
                            Some(z0) => z0 + ((h - z0) / s).floor() * s,
                            None => h,
                        }
                    })
                    .collect()
            })
            .collect();
        mean_plane_ra(&HeightField {
            origin: lo,
            spacing: [s, s],
            heights,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec() -> GaussianSpec {
        GaussianSpec {
            min: [0.0, 0.0],
            max: [2.24e-4, 2.24e-4],
            mean_z: 0.0,
            ra: 6e-6,
            correlation_length: 1.5e-5,
            seed: 7,
        }
    }

    /// The Ra of what is generated is near the target (measured, not imposed), the
    /// autocorrelation at one correlation length near 1/e, and the surface a function of
    /// the seed and the position only.
    #[test]
    fn gaussian_surface_has_its_ra_and_correlation_length() {
        let surf = RoughSurface::gaussian(&spec());
        let ra = surf.ra(surf.field.spacing[0]);
        assert!((ra / 6e-6 - 1.0).abs() < 0.05, "Ra {ra}");
        assert!(ra != 6e-6);
        let h = &surf.field.heights;
        let (ny, nx) = (h.len(), h[0].len());
        let all: Vec<f64> = h.iter().flatten().copied().collect();
        let mean = all.iter().sum::<f64>() / all.len() as f64;
        // Lag of 4 nodes = one correlation length.
        let var: f64 = (0..ny)
            .flat_map(|j| (0..nx - 4).map(move |i| (j, i)))
            .map(|(j, i)| (h[j][i] - mean).powi(2))
            .sum();
        let cov: f64 = (0..ny)
            .flat_map(|j| (0..nx - 4).map(move |i| (j, i)))
            .map(|(j, i)| (h[j][i] - mean) * (h[j][i + 4] - mean))
            .sum();
        let c = cov / var;
        assert!((c - (-1.0f64).exp()).abs() < 0.1, "autocorrelation {c}");
        // Same seed, same surface; another seed, another one.
        assert_eq!(RoughSurface::gaussian(&spec()).field.heights, *h);
        let other = RoughSurface::gaussian(&GaussianSpec { seed: 8, ..spec() });
        assert_ne!(other.field.heights, *h);
        // A larger extent holds the same heights where they overlap.
        let big = RoughSurface::gaussian(&GaussianSpec {
            min: [-1e-4, -5e-5],
            max: [3e-4, 3e-4],
            ..spec()
        });
        for (x, y) in [(1e-5, 2e-5), (1.7e-4, 0.9e-4), (2.2e-4, 2.2e-4)] {
            let (a, b) = (surf.field.height(x, y), big.field.height(x, y));
            assert!((a - b).abs() < 1e-18, "{a} {b} at {x}, {y}");
        }
    }

    /// Pockets make undercuts: columns where solid lies above open space.
    #[test]
    fn pockets_leave_overhangs() {
        let u = UndercutSpec {
            per_area: 2e8,
            semi_axes: Vec3::new(8e-6, 8e-6, 5e-6),
            depth: 3e-6,
            seed: 1,
        };
        let surf = RoughSurface::gaussian(&spec()).with_undercuts(&u);
        assert_eq!(surf.pockets.len(), 10);
        // A pocket overhangs where open space inside it has solid straight above.
        let overhangs = |surf: &RoughSurface| {
            let a = u.semi_axes;
            surf.pockets
                .iter()
                .filter(|p| {
                    (-9..=9).any(|i| {
                        (-9..=9).any(|j| {
                            let x = p.centre
                                + Vec3::new(i as f64 * 0.1 * a.x, j as f64 * 0.1 * a.y, 0.0);
                            !surf.solid(&x)
                                && (1..60).any(|k| surf.solid(&(x + Vec3::z() * (k as f64 * 2e-7))))
                        })
                    })
                })
                .count()
        };
        let n = overhangs(&surf);
        assert!(n >= 8, "{n} of 10 pockets overhang");

        // phi is a distance near the surface: |grad phi| near 1 away from the pockets.
        let x = Vec3::new(1e-5, 1e-5, surf.field.height(1e-5, 1e-5) + 5e-7);
        let e = 1e-7;
        let phi = |y: Vec3| surf.phi(&y, 1e-5);
        let n = Vec3::new(
            phi(x + Vec3::x() * e) - phi(x - Vec3::x() * e),
            phi(x + Vec3::y() * e) - phi(x - Vec3::y() * e),
            phi(x + Vec3::z() * e) - phi(x - Vec3::z() * e),
        ) / (2.0 * e);
        assert!((n.norm() - 1.0).abs() < 0.2, "{}", n.norm());
    }

    /// A flat field samples whole layers.
    #[test]
    fn flat_field_samples_layers() {
        let flat = RoughSurface::from_field(HeightField {
            origin: [0.0, 0.0],
            spacing: [1.0, 1.0],
            heights: vec![vec![0.0; 3]; 3],
        });
        let wall = flat.sample(0.25, 0.0, 0.5, f64::NEG_INFINITY);
        assert_eq!(wall.len(), 8 * 8 * 2);
        let sub = flat.sample(0.25, 0.0, f64::INFINITY, -1.0);
        assert_eq!(sub.len(), 8 * 8 * 4);
    }
}
