//! The top view of a set of particles as a raster of square cells: area, perimeter,
//! circularity and largest Feret diameter.

use std::collections::BTreeSet;

/// Cells (i, j) of side `cell` [m] holding at least one particle: cell (i, j) covers
/// [i s, (i + 1) s) x [j s, (j + 1) s).
#[derive(Clone, Debug, Default)]
pub struct Footprint {
    /// Cell side [m].
    pub cell: f64,
    /// Filled cells.
    pub cells: BTreeSet<(i64, i64)>,
}

impl Footprint {
    /// The footprint of points (x, y) [m] at cell side `cell`.
    pub fn of(points: impl Iterator<Item = [f64; 2]>, cell: f64) -> Self {
        let cells = points
            .map(|p| ((p[0] / cell).floor() as i64, (p[1] / cell).floor() as i64))
            .collect();
        Self { cell, cells }
    }

    /// Area [m^2].
    pub fn area(&self) -> f64 {
        self.cells.len() as f64 * self.cell * self.cell
    }

    /// Diameter of the circle of the same area [m].
    pub fn equivalent_diameter(&self) -> f64 {
        (4.0 * self.area() / std::f64::consts::PI).sqrt()
    }

    /// Perimeter [m]: the raster's edges between filled and empty cells, times pi / 4 (the
    /// staircase of a smooth convex curve is 4 / pi times its length on average over
    /// orientations, Cauchy-Crofton), so a disk reads its own perimeter.
    pub fn perimeter(&self) -> f64 {
        let mut edges = 0usize;
        for &(i, j) in &self.cells {
            for (di, dj) in [(1, 0), (-1, 0), (0, 1), (0, -1)] {
                if !self.cells.contains(&(i + di, j + dj)) {
                    edges += 1;
                }
            }
        }
        0.25 * std::f64::consts::PI * edges as f64 * self.cell
    }

    /// Circularity 4 pi A / P^2: 1 for a disk, less for irregular or torn shapes.
    pub fn circularity(&self) -> f64 {
        let p = self.perimeter();
        if p > 0.0 {
            4.0 * std::f64::consts::PI * self.area() / (p * p)
        } else {
            0.0
        }
    }

    /// Largest Feret (caliper) diameter [m]: the largest distance between cell corners,
    /// over the convex hull of the corners.
    pub fn max_feret(&self) -> f64 {
        let mut pts: Vec<(i64, i64)> = self
            .cells
            .iter()
            .flat_map(|&(i, j)| [(i, j), (i + 1, j), (i, j + 1), (i + 1, j + 1)])
            .collect();
        pts.sort_unstable();
        pts.dedup();
        let hull = convex_hull(&pts);
        let mut best = 0i64;
        for (a, p) in hull.iter().enumerate() {
            for q in &hull[a + 1..] {
                let (dx, dy) = (p.0 - q.0, p.1 - q.1);
                best = best.max(dx * dx + dy * dy);
            }
        }
        (best as f64).sqrt() * self.cell
    }
}

/// Convex hull of sorted, distinct integer points (Andrew's monotone chain).
fn convex_hull(pts: &[(i64, i64)]) -> Vec<(i64, i64)> {
    if pts.len() < 3 {
        return pts.to_vec();
    }
    let cross = |o: (i64, i64), a: (i64, i64), b: (i64, i64)| {
        (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0)
    };
    let mut lower: Vec<(i64, i64)> = Vec::new();
    for &p in pts {
        while lower.len() >= 2 && cross(lower[lower.len() - 2], lower[lower.len() - 1], p) <= 0 {
            lower.pop();
        }
        lower.push(p);
    }
    let mut upper: Vec<(i64, i64)> = Vec::new();
    for &p in pts.iter().rev() {
        while upper.len() >= 2 && cross(upper[upper.len() - 2], upper[upper.len() - 1], p) <= 0 {
            upper.pop();
        }
        upper.push(p);
    }
    lower.pop();
    upper.pop();
    lower.extend(upper);
    lower
}

#[cfg(test)]
mod tests {
    use super::*;

    fn disk(r: f64, cell: f64) -> Footprint {
        let n = (r / cell).ceil() as i64 + 1;
        let pts = (-n..=n)
            .flat_map(|i| (-n..=n).map(move |j| (i, j)))
            .filter_map(|(i, j)| {
                let (x, y) = ((i as f64 + 0.5) * cell, (j as f64 + 0.5) * cell);
                (x * x + y * y < r * r).then_some([x, y])
            });
        Footprint::of(pts, cell)
    }

    /// A rasterised disk: area, diameter, circularity near 1; a thin bar far below.
    #[test]
    fn disk_and_bar() {
        let d = disk(50.0, 1.0);
        assert!((d.equivalent_diameter() / 100.0 - 1.0).abs() < 0.01);
        assert!(
            (d.max_feret() / 100.0 - 1.0).abs() < 0.03,
            "{}",
            d.max_feret()
        );
        let c = d.circularity();
        assert!((c - 1.0).abs() < 0.06, "disk circularity {c}");
        let bar = Footprint::of((0..100).map(|i| [i as f64 + 0.5, 0.5]), 1.0);
        assert!(bar.circularity() < 0.1, "{}", bar.circularity());
        assert!((bar.max_feret() - (100.0f64 * 100.0 + 1.0).sqrt()).abs() < 1e-9);
        // An irregular (star-like) splat is less circular than the disk.
        let star = Footprint::of(
            d.cells
                .iter()
                .filter(|&&(i, j)| {
                    let a = (j as f64).atan2(i as f64);
                    let r = ((i * i + j * j) as f64).sqrt();
                    r < 30.0 + 20.0 * (5.0 * a).cos()
                })
                .map(|&(i, j)| [i as f64 + 0.5, j as f64 + 0.5]),
            1.0,
        );
        assert!(star.circularity() < 0.75 * c, "{}", star.circularity());
    }
}
