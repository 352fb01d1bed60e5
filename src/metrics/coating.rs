//! Material filling space: the colour field of a set of particles, the build-up's coating
//! (porosity, thickness, deposited fraction) and the grit cases' undercut filling.
//!
//! A point is inside the material when the colour c(p) = sum_j V_j W(|p - x_j|) of the
//! particles, with the solver's kernel and the particles' rest volumes, exceeds 1/2 (1 in
//! dense material at rest, 1/2 at a flat free surface).

use crate::grid::HashGrid;
use splat_solver::Vec3;
use splat_solver::kernel::Kernel;
use splat_solver::rough_surface::RoughSurface;

/// Particles binned for colour evaluation.
pub struct Colour<'a> {
    x: &'a [Vec3],
    volume: &'a [f64],
    kernel: Kernel,
    grid: HashGrid<usize>,
}

impl<'a> Colour<'a> {
    /// The colour field of particles `x` with volumes `volume`, restricted to `members`.
    pub fn new(x: &'a [Vec3], volume: &'a [f64], members: &[usize], kernel: Kernel) -> Self {
        let mut grid = HashGrid::new(kernel.support_radius());
        for &i in members {
            grid.insert(&x[i], i);
        }
        Self {
            x,
            volume,
            kernel,
            grid,
        }
    }

    /// c(p).
    pub fn at(&self, p: &Vec3) -> f64 {
        self.grid
            .near(p)
            .map(|&j| self.volume[j] * self.kernel.w((self.x[j] - p).norm()))
            .sum()
    }

    /// Whether p lies inside the material.
    pub fn inside(&self, p: &Vec3) -> bool {
        self.at(p) > 0.5
    }
}

/// The coating of a build-up over a flat surface at z = `surface_z`.
#[derive(Clone, Debug, Default)]
pub struct Coating {
    /// Void volume fraction inside the envelope [-].
    pub porosity: f64,
    /// Mean thickness of the covered columns \[m\].
    pub thickness_mean: f64,
    /// Covered columns over the region's columns [-].
    pub coverage: f64,
    /// (x, y, z) \[m\] of the void voxels in the row of columns through the region's middle
    /// (the section the report draws).
    pub section_voids: Vec<[f64; 3]>,
}

/// The coating formed by particles `members` of `x` over the region [lo, hi] (x, y): per
/// column of side s, the envelope runs from the surface to the top of the highest member
/// in the column (its height plus s / 2); voxels of side s inside it whose centre has
/// colour <= 1/2 are voids.
pub fn coating(
    colour: &Colour,
    members: &[usize],
    surface_z: f64,
    lo: [f64; 2],
    hi: [f64; 2],
    s: f64,
) -> Coating {
    let x = colour.x;
    let n = [0, 1].map(|k| ((hi[k] - lo[k]) / s).floor().max(1.0) as usize);
    let mut top = vec![f64::NEG_INFINITY; n[0] * n[1]];
    for &i in members {
        let (ci, cj) = (
            ((x[i].x - lo[0]) / s).floor(),
            ((x[i].y - lo[1]) / s).floor(),
        );
        if ci < 0.0 || cj < 0.0 || ci >= n[0] as f64 || cj >= n[1] as f64 {
            continue;
        }
        let c = cj as usize * n[0] + ci as usize;
        top[c] = top[c].max(x[i].z - surface_z + 0.5 * s);
    }
    let (mut voxels, mut voids, mut covered, mut thick) = (0usize, 0usize, 0usize, 0.0);
    let mut section_voids = Vec::new();
    let mid = n[1] / 2;
    for j in 0..n[1] {
        for i in 0..n[0] {
            let t = top[j * n[0] + i];
            if t <= 0.0 {
                continue;
            }
            covered += 1;
            thick += t;
            let layers = (t / s).round().max(1.0) as usize;
            for k in 0..layers {
                let p = Vec3::new(
                    lo[0] + (i as f64 + 0.5) * s,
                    lo[1] + (j as f64 + 0.5) * s,
                    surface_z + (k as f64 + 0.5) * s,
                );
                voxels += 1;
                if !colour.inside(&p) {
                    voids += 1;
                    if j == mid {
                        section_voids.push([p.x, p.y, p.z]);
                    }
                }
            }
        }
    }
    Coating {
        porosity: if voxels > 0 {
            voids as f64 / voxels as f64
        } else {
            0.0
        },
        thickness_mean: if covered > 0 {
            thick / covered as f64
        } else {
            0.0
        },
        coverage: covered as f64 / (n[0] * n[1]) as f64,
        section_voids,
    }
}

/// Fraction of the undercut cavity volume under the footprint (pocket space below the
/// height field, in columns of `footprint` cells) that the splat's material fills, sampled
/// at spacing s / 2; None when no cavity lies under the footprint.
pub fn undercut_fill(
    surface: &RoughSurface,
    colour: &Colour,
    footprint: &super::footprint::Footprint,
    s: f64,
) -> Option<f64> {
    let cell = footprint.cell;
    let d = 0.5 * s;
    let (mut cavity, mut filled) = (0usize, 0usize);
    for p in &surface.pockets {
        let a = p.semi_axes;
        let m = [a.x, a.y, a.z].map(|v| (v / d).ceil() as i64);
        for k in -m[2]..=m[2] {
            for j in -m[1]..=m[1] {
                for i in -m[0]..=m[0] {
                    let o = Vec3::new(i as f64, j as f64, k as f64) * d;
                    if o.component_div(&a).norm_squared() >= 1.0 {
                        continue;
                    }
                    let q = p.centre + o;
                    if q.z >= surface.field.height(q.x, q.y) {
                        continue; // open air above the height field, not a cavity
                    }
                    let key = ((q.x / cell).floor() as i64, (q.y / cell).floor() as i64);
                    if !footprint.cells.contains(&key) {
                        continue;
                    }
                    cavity += 1;
                    if colour.inside(&q) {
                        filled += 1;
                    }
                }
            }
        }
    }
    (cavity > 0).then(|| filled as f64 / cavity as f64)
}

#[cfg(test)]
mod tests {
    use super::*;
    use splat_solver::kernel::KernelKind;

    /// A dense slab is not porous; with a cube cut out of it, the porosity is the cube's
    /// share of the envelope.
    #[test]
    fn porosity_of_a_slab_with_a_hole() {
        let s = 1.0;
        let kernel = Kernel::new(KernelKind::CubicSpline, 2.0 * s);
        let mut x = Vec::new();
        for k in 0..10 {
            for j in 0..20 {
                for i in 0..20 {
                    let inside_hole =
                        (5..11).contains(&i) && (5..11).contains(&j) && (2..8).contains(&k);
                    if !inside_hole {
                        x.push(Vec3::new(i as f64 + 0.5, j as f64 + 0.5, k as f64 + 0.5));
                    }
                }
            }
        }
        let v = vec![1.0; x.len()];
        let all: Vec<usize> = (0..x.len()).collect();
        let c = Colour::new(&x, &v, &all, kernel);
        assert!((c.at(&Vec3::new(15.0, 15.0, 5.0)) - 1.0).abs() < 0.05);
        assert!(c.at(&Vec3::new(8.0, 8.0, 5.0)) < 0.01);
        let dense = {
            let x2: Vec<Vec3> = (0..10)
                .flat_map(|k| {
                    (0..20).flat_map(move |j| {
                        (0..20)
                            .map(move |i| Vec3::new(i as f64 + 0.5, j as f64 + 0.5, k as f64 + 0.5))
                    })
                })
                .collect();
            let v2 = vec![1.0; x2.len()];
            let all2: Vec<usize> = (0..x2.len()).collect();
            let c2 = Colour::new(&x2, &v2, &all2, kernel);
            coating(&c2, &all2, 0.0, [4.0, 4.0], [16.0, 16.0], s)
        };
        assert!(dense.porosity < 1e-12, "{dense:?}");
        assert!((dense.thickness_mean - 10.0).abs() < 1e-12);
        assert!((dense.coverage - 1.0).abs() < 1e-12);
        let holed = coating(&c, &all, 0.0, [4.0, 4.0], [16.0, 16.0], s);
        // The hole: 6 x 6 x 6 of 12 x 12 x 10 voxels; its rim voxels read about 1/2.
        let want = 216.0 / 1440.0;
        assert!(
            (holed.porosity / want - 1.0).abs() < 0.5,
            "{holed:?} vs {want}"
        );
        assert!(holed.porosity > 0.05);
    }

    /// A pocket under the footprint: filled with particles it reads 1, empty 0.
    #[test]
    fn undercut_fill_of_a_filled_and_an_empty_pocket() {
        use splat_solver::rough_surface::{Pocket, RoughSurface};
        use splat_solver::sampling::HeightField;
        let s = 1.0;
        let kernel = Kernel::new(KernelKind::CubicSpline, 2.0 * s);
        let mut surf = RoughSurface::from_field(HeightField {
            origin: [0.0, 0.0],
            spacing: [10.0, 10.0],
            heights: vec![vec![0.0; 5]; 5],
        });
        surf.pockets.push(Pocket {
            centre: Vec3::new(20.0, 20.0, -1.0),
            semi_axes: Vec3::new(4.0, 4.0, 3.0),
        });
        // A splat layer on the surface, and the particles filling the pocket.
        let mut x = Vec::new();
        for j in 10..30 {
            for i in 10..30 {
                x.push(Vec3::new(i as f64 + 0.5, j as f64 + 0.5, 0.5));
            }
        }
        let layer = x.len();
        for k in -5..0 {
            for j in 14..26 {
                for i in 14..26 {
                    let p = Vec3::new(i as f64 + 0.5, j as f64 + 0.5, k as f64 + 0.5);
                    if surf.phi(&p, 2.0) > 0.0 {
                        x.push(p);
                    }
                }
            }
        }
        let v = vec![1.0; x.len()];
        let fp = super::super::footprint::Footprint::of(x[..layer].iter().map(|p| [p.x, p.y]), s);
        let all: Vec<usize> = (0..x.len()).collect();
        let full = undercut_fill(&surf, &Colour::new(&x, &v, &all, kernel), &fp, s).unwrap();
        assert!(full > 0.8, "filled pocket reads {full}");
        let top: Vec<usize> = (0..layer).collect();
        let empty = undercut_fill(&surf, &Colour::new(&x, &v, &top, kernel), &fp, s).unwrap();
        assert!(empty < 0.3, "empty pocket reads {empty}");
        // A footprint over the pocket's edge but not its centre counts the cavity under it.
        let edge = super::super::footprint::Footprint::of(
            x[..layer].iter().filter(|p| p.x < 18.0).map(|p| [p.x, p.y]),
            s,
        );
        let part = undercut_fill(&surf, &Colour::new(&x, &v, &all, kernel), &edge, s);
        assert!(part.is_some_and(|f| f > 0.8), "{part:?}");
        // No pocket under an empty footprint.
        let none = super::super::footprint::Footprint::default();
        assert!(undercut_fill(&surf, &Colour::new(&x, &v, &all, kernel), &none, s).is_none());
    }
}
