//! Lattice sampling of fluid bodies and wall surfaces.
//!
//! Fluid fills cells of a cubic lattice of spacing `s = 2r` (one particle at each cell
//! centre). Walls are sampled in `layers` sheets behind their surface at depths
//! (l + 1/2) s, so that a fluid lattice touching the surface sees the wall particles at the
//! lattice spacing; Akinci volumes (see [`crate::model::boundary::akinci2012`]) absorb the
//! small tangential stretching used to fit whole cells to a face, or each wall particle keeps
//! the volume of its sampling cell (exact for a fluid lattice at rest against the wall).

use crate::Vec3;

/// Wall particles and the volume of each one's sampling cell [m^3].
#[derive(Clone, Debug, Default)]
pub struct WallSample {
    /// Positions \[m\].
    pub x: Vec<Vec3>,
    /// Sampling-cell volumes [m^3].
    pub volume: Vec<f64>,
}

/// Number of whole lattice cells of spacing `s` in a length `l` (rounding off to 1e-6 s).
fn cells(l: f64, s: f64) -> usize {
    (l / s + 1e-6).floor().max(0.0) as usize
}

/// Cell centres of an axis-aligned block [min, max] at spacing s.
pub fn block(min: Vec3, max: Vec3, s: f64) -> Vec<Vec3> {
    let n = [0, 1, 2].map(|k| cells(max[k] - min[k], s));
    let mut out = Vec::with_capacity(n[0] * n[1] * n[2]);
    for k in 0..n[2] {
        for j in 0..n[1] {
            for i in 0..n[0] {
                out.push(min + Vec3::new(i as f64 + 0.5, j as f64 + 0.5, k as f64 + 0.5) * s);
            }
        }
    }
    out
}

/// Lattice points (cell-centred about `center`) strictly inside a sphere of diameter d.
pub fn sphere(center: Vec3, d: f64, s: f64) -> Vec<Vec3> {
    ellipsoid(center, Vec3::repeat(0.5 * d), s)
}

/// Lattice points (spacing s) inside the ellipsoid with semi-axes `semi` \[m\] around `center`.
pub fn ellipsoid(center: Vec3, semi: Vec3, s: f64) -> Vec<Vec3> {
    let m = (semi.max() / s).ceil() as i64 + 1;
    let mut out = Vec::new();
    for k in -m..m {
        for j in -m..m {
            for i in -m..m {
                let p = Vec3::new(i as f64 + 0.5, j as f64 + 0.5, k as f64 + 0.5) * s;
                if p.component_div(&semi).norm_squared() < 1.0 {
                    out.push(center + p);
                }
            }
        }
    }
    out
}

/// Coordinates along one axis of a box wall: (position, depth outside the box (-1 inside),
/// spacing there).
fn axis_coords(lo: f64, hi: f64, s: f64, layers: usize) -> Vec<(f64, i64, f64)> {
    let m = cells(hi - lo, s).max(1);
    let st = (hi - lo) / m as f64;
    let mut v = Vec::new();
    for l in (0..layers).rev() {
        v.push((lo - (l as f64 + 0.5) * s, l as i64, s));
    }
    for k in 0..m {
        v.push((lo + (k as f64 + 0.5) * st, -1, st));
    }
    for l in 0..layers {
        v.push((hi + (l as f64 + 0.5) * s, l as i64, s));
    }
    v
}

/// Wall particles behind the inside faces of the box [min, max] (fluid inside), edges and
/// corners included; `open_top` omits the +z face (side walls then end at max.z).
pub fn box_walls(min: Vec3, max: Vec3, s: f64, layers: usize, open_top: bool) -> WallSample {
    let ax = [0, 1, 2].map(|k| axis_coords(min[k], max[k], s, layers));
    let mut out = WallSample::default();
    for &(z, dz, sz) in &ax[2] {
        if open_top && z > max.z {
            continue;
        }
        for &(y, dy, sy) in &ax[1] {
            for &(x, dx, sx) in &ax[0] {
                if dx.max(dy).max(dz) >= 0 {
                    out.x.push(Vec3::new(x, y, z));
                    out.volume.push(sx * sy * sz);
                }
            }
        }
    }
    out
}

/// Two unit tangents completing the unit normal `n` to a right-handed frame.
pub fn tangents(n: Vec3) -> (Vec3, Vec3) {
    let a = if n.x.abs() < 0.9 {
        Vec3::x()
    } else {
        Vec3::y()
    };
    let t1 = n.cross(&a).normalize();
    (t1, n.cross(&t1))
}

/// Wall particles behind a rectangle centred at `point` with unit normal `normal` (fluid
/// on the side the normal points to) and extents `size` along the two tangents.
pub fn plane(point: Vec3, normal: Vec3, size: [f64; 2], s: f64, layers: usize) -> WallSample {
    let (t1, t2) = tangents(normal);
    let m = [0, 1].map(|k| cells(size[k], s).max(1));
    let st = [0, 1].map(|k| size[k] / m[k] as f64);
    let mut out = WallSample::default();
    for l in 0..layers {
        let depth = (l as f64 + 0.5) * s;
        for j in 0..m[1] {
            for i in 0..m[0] {
                let u = (i as f64 + 0.5) * st[0] - 0.5 * size[0];
                let v = (j as f64 + 0.5) * st[1] - 0.5 * size[1];
                out.x.push(point + t1 * u + t2 * v - normal * depth);
                out.volume.push(st[0] * st[1] * s);
            }
        }
    }
    out
}

/// A height field z = h(x, y), bilinear between grid nodes `heights[iy][ix]` at
/// `origin + (ix, iy) * spacing`.
#[derive(Clone, Debug)]
pub struct HeightField {
    /// (x, y) of node (0, 0) \[m\].
    pub origin: [f64; 2],
    /// Node spacing \[m\].
    pub spacing: [f64; 2],
    /// Heights \[m\], rows along y.
    pub heights: Vec<Vec<f64>>,
}

impl HeightField {
    /// Extent (x_max, y_max) of the grid \[m\].
    pub fn max(&self) -> [f64; 2] {
        let nx = self.heights[0].len() - 1;
        let ny = self.heights.len() - 1;
        [
            self.origin[0] + nx as f64 * self.spacing[0],
            self.origin[1] + ny as f64 * self.spacing[1],
        ]
    }

    /// Bilinear height at (x, y), clamped to the grid.
    pub fn height(&self, x: f64, y: f64) -> f64 {
        let nx = self.heights[0].len() - 1;
        let ny = self.heights.len() - 1;
        let fx = ((x - self.origin[0]) / self.spacing[0]).clamp(0.0, nx as f64);
        let fy = ((y - self.origin[1]) / self.spacing[1]).clamp(0.0, ny as f64);
        let (ix, iy) = (
            (fx.floor() as usize).min(nx - 1),
            (fy.floor() as usize).min(ny - 1),
        );
        let (u, v) = (fx - ix as f64, fy - iy as f64);
        let h = &self.heights;
        (1.0 - v) * ((1.0 - u) * h[iy][ix] + u * h[iy][ix + 1])
            + v * ((1.0 - u) * h[iy + 1][ix] + u * h[iy + 1][ix + 1])
    }

    /// Wall particles below the surface (fluid above), sheets at depths (l + 1/2) s.
    pub fn sample(&self, s: f64, layers: usize) -> WallSample {
        let max = self.max();
        let m = [0, 1].map(|k| cells(max[k] - self.origin[k], s).max(1));
        let st = [0, 1].map(|k| (max[k] - self.origin[k]) / m[k] as f64);
        let mut out = WallSample::default();
        for l in 0..layers {
            for j in 0..m[1] {
                for i in 0..m[0] {
                    let x = self.origin[0] + (i as f64 + 0.5) * st[0];
                    let y = self.origin[1] + (j as f64 + 0.5) * st[1];
                    out.x
                        .push(Vec3::new(x, y, self.height(x, y) - (l as f64 + 0.5) * s));
                    out.volume.push(st[0] * st[1] * s);
                }
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn block_counts_whole_cells() {
        assert_eq!(
            block(Vec3::zeros(), Vec3::new(1.0, 0.5, 0.3), 0.1).len(),
            10 * 5 * 3
        );
    }

    #[test]
    fn box_walls_count_shells() {
        // 4 x 4 x 4 cells, 1 layer: 6^3 - 4^3 particles.
        let w = box_walls(Vec3::zeros(), Vec3::repeat(0.4), 0.1, 1, false);
        assert_eq!(w.x.len(), 6 * 6 * 6 - 4 * 4 * 4);
        let open = box_walls(Vec3::zeros(), Vec3::repeat(0.4), 0.1, 1, true);
        assert_eq!(open.x.len(), 6 * 6 * 5 - 4 * 4 * 4);
        assert!(w.x.iter().all(|p| (0..3).any(|k| p[k] < 0.0 || p[k] > 0.4)));
        assert!(w.volume.iter().all(|&v| (v - 1e-3).abs() < 1e-15));
    }

    #[test]
    fn sphere_volume_matches_lattice_count() {
        let s = 0.05;
        let n = sphere(Vec3::zeros(), 2.0, s).len() as f64;
        let exact = 4.0 / 3.0 * std::f64::consts::PI / s.powi(3);
        assert!((n / exact - 1.0).abs() < 0.01);
    }

    #[test]
    fn plane_lies_behind_surface() {
        let n = Vec3::new(0.0, 0.0, 1.0);
        let p = plane(Vec3::new(0.0, 0.0, 1.0), n, [1.0, 2.0], 0.1, 2);
        assert_eq!(p.x.len(), 10 * 20 * 2);
        assert!(p.x.iter().all(|q| q.z < 1.0 && q.z > 0.8));
    }

    #[test]
    fn height_field_interpolates() {
        let hf = HeightField {
            origin: [0.0, 0.0],
            spacing: [1.0, 1.0],
            heights: vec![vec![0.0, 1.0], vec![2.0, 3.0]],
        };
        assert_eq!(hf.height(0.5, 0.5), 1.5);
        assert_eq!(hf.height(1.0, 0.0), 1.0);
    }
}
