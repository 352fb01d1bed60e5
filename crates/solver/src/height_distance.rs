//! Distance from a point to a height field's surface z = h(x, y) (bilinear in each cell),
//! found among the cells that can hold a closer point than the vertical one.
//!
//! Each cell's bilinear patch is represented by its four half-cells' bilinear midpoints: 2 x 2
//! sub-cells of two triangles each, within (h00 + h11 - h01 - h10) / 16 of the patch. A
//! cell is skipped when the box of its lateral extent and its node heights lies farther than
//! the closest point found so far (the patch lies inside that box).

use crate::Vec3;
use crate::sampling::HeightField;

/// Distance \[m\] from `p` to the surface of `f`, exact (to the triangulation) where it is
/// at most `cap`; where it is farther, a value above `cap` (at most the vertical distance
/// |z - h(x, y)|). Beyond the field's extent the surface continues at its edge heights.
pub fn distance(f: &HeightField, p: &Vec3, cap: f64) -> f64 {
    let vertical = (p.z - f.height(p.x, p.y)).abs();
    let mut best = vertical;
    let reach = vertical.min(cap);
    if reach <= 0.0 {
        return best;
    }
    let nx = f.heights[0].len() - 1;
    let ny = f.heights.len() - 1;
    let (dx, dy) = (f.spacing[0], f.spacing[1]);
    let cell = |v: f64, o: f64, d: f64, n: usize| {
        ((v - o) / d).floor().clamp(0.0, (n - 1) as f64) as usize
    };
    let (i0, i1) = (
        cell(p.x - reach, f.origin[0], dx, nx),
        cell(p.x + reach, f.origin[0], dx, nx),
    );
    let (j0, j1) = (
        cell(p.y - reach, f.origin[1], dy, ny),
        cell(p.y + reach, f.origin[1], dy, ny),
    );
    for j in j0..=j1 {
        let (y0, y1) = (
            f.origin[1] + j as f64 * dy,
            f.origin[1] + (j + 1) as f64 * dy,
        );
        let ly = (y0 - p.y).max(p.y - y1).max(0.0);
        if ly >= best {
            continue;
        }
        for i in i0..=i1 {
            let (x0, x1) = (
                f.origin[0] + i as f64 * dx,
                f.origin[0] + (i + 1) as f64 * dx,
            );
            let lx = (x0 - p.x).max(p.x - x1).max(0.0);
            let h = [
                f.heights[j][i],
                f.heights[j][i + 1],
                f.heights[j + 1][i],
                f.heights[j + 1][i + 1],
            ];
            let (lo, hi) = h
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &z| {
                    (a.min(z), b.max(z))
                });
            let lz = (lo - p.z).max(p.z - hi).max(0.0);
            if lx * lx + ly * ly + lz * lz >= best * best {
                continue;
            }
            best = best.min(patch(p, [x0, y0], [dx, dy], h));
        }
    }
    best
}

/// Distance from `p` to the cell patch at corner `o`, size `d`, node heights `h` (h00, h10,
/// h01, h11), as eight triangles over its 3 x 3 bilinear points.
fn patch(p: &Vec3, o: [f64; 2], d: [f64; 2], h: [f64; 4]) -> f64 {
    let at = |a: usize, b: usize| {
        let (u, v) = (0.5 * a as f64, 0.5 * b as f64);
        let z = (1.0 - v) * ((1.0 - u) * h[0] + u * h[1]) + v * ((1.0 - u) * h[2] + u * h[3]);
        Vec3::new(o[0] + u * d[0], o[1] + v * d[1], z)
    };
    let mut best = f64::INFINITY;
    for b in 0..2 {
        for a in 0..2 {
            let (q00, q10, q01, q11) = (at(a, b), at(a + 1, b), at(a, b + 1), at(a + 1, b + 1));
            best = best
                .min(triangle(p, &q00, &q10, &q11))
                .min(triangle(p, &q00, &q11, &q01));
        }
    }
    best
}

/// Distance from `p` to triangle (a, b, c) (closest point by Voronoi regions, Ericson,
/// Real-Time Collision Detection, 2005, Sec. 5.1.5).
pub fn triangle(p: &Vec3, a: &Vec3, b: &Vec3, c: &Vec3) -> f64 {
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(&ap), ac.dot(&ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return ap.norm();
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(&bp), ac.dot(&bp));
    if d3 >= 0.0 && d4 <= d3 {
        return bp.norm();
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return (p - (a + ab * (d1 / (d1 - d3)))).norm();
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(&cp), ac.dot(&cp));
    if d6 >= 0.0 && d5 <= d6 {
        return cp.norm();
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return (p - (a + ac * (d2 / (d2 - d6)))).norm();
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return (p - (b + (c - b) * w)).norm();
    }
    let denom = 1.0 / (va + vb + vc);
    let (v, w) = (vb * denom, vc * denom);
    (p - (a + ab * v + ac * w)).norm()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plane(slope: f64, n: usize, d: f64) -> HeightField {
        HeightField {
            origin: [0.0, 0.0],
            spacing: [d, d],
            heights: (0..n)
                .map(|_| (0..n).map(|i| slope * i as f64 * d).collect())
                .collect(),
        }
    }

    #[test]
    fn distance_to_an_inclined_plane_is_the_normal_distance() {
        // z = 0.5 x: the distance of (x, y, z) is |z - 0.5 x| / sqrt(1.25), on any grid.
        for (n, d) in [(11, 0.1), (101, 0.01), (501, 0.002)] {
            let f = plane(0.5, n, d);
            let p = Vec3::new(0.5, 0.5, 0.45);
            let want = (0.45f64 - 0.25).abs() / 1.25f64.sqrt();
            let got = distance(&f, &p, 1.0);
            assert!((got - want).abs() < 1e-12, "{n}: {got} vs {want}");
        }
    }

    #[test]
    fn a_fine_sawtooth_is_as_far_as_its_highest_point() {
        // Teeth 0.5 high every 2 nodes of 0.01: a point 3 above the tips is 3 away, where
        // the first-order estimate (z - h) / sqrt(1 + |grad h|^2) reads about 0.06 of it.
        let n = 201;
        let f = HeightField {
            origin: [0.0, 0.0],
            spacing: [0.01, 0.01],
            heights: (0..n)
                .map(|_| {
                    (0..n)
                        .map(|i| if i % 2 == 0 { 0.25 } else { -0.25 })
                        .collect()
                })
                .collect(),
        };
        // Halfway between a ridge and a trough: the ridge at x = 1 is the closest point.
        let p = Vec3::new(1.005, 1.0, 3.25);
        let want = (0.005f64.powi(2) + 9.0).sqrt();
        assert!((distance(&f, &p, 4.0) - want).abs() < 1e-12);
        // Within a cap shorter than the distance: a value above the cap.
        assert!(distance(&f, &p, 1.0) > 1.0);
    }

    #[test]
    fn triangle_regions() {
        let (a, b, c) = (Vec3::zeros(), Vec3::x(), Vec3::y());
        assert!((triangle(&Vec3::new(0.2, 0.2, 2.0), &a, &b, &c) - 2.0).abs() < 1e-15);
        assert!((triangle(&Vec3::new(-1.0, -1.0, 0.0), &a, &b, &c) - 2f64.sqrt()).abs() < 1e-15);
        assert!((triangle(&Vec3::new(0.5, -1.0, 0.0), &a, &b, &c) - 1.0).abs() < 1e-15);
        assert!((triangle(&Vec3::new(1.0, 1.0, 0.0), &a, &b, &c) - 0.5f64.sqrt()).abs() < 1e-15);
    }
}
