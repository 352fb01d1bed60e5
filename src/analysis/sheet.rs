//! Taylor-Culick retraction of a free liquid sheet (G.I. Taylor, "The dynamics of thin
//! sheets of fluid. III. Disintegration of fluid sheets", Proc. R. Soc. A 253 (1959) 313;
//! F.E.C. Culick, "Comments on a ruptured soap film", J. Appl. Phys. 31 (1960) 1128): the
//! rim of a sheet of thickness h, pulled by the surface tension of both faces, gathers the
//! sheet it sweeps and moves at v = sqrt(2 sigma / (rho h)) once the start is forgotten,
//! whatever the viscosity.

use std::collections::BTreeMap;

use crate::case::{Case, FluidBody};
use splat_solver::pipeline::Solver;
use splat_solver::state::Phase;

/// Half the x extent of the sheet, the largest connected part of the fluid (particles
/// within one support radius of each other), to its particles' outer surfaces \[m\] (0
/// without fluid): drops shed from the rim do not move its edge.
pub fn half_length(solver: &Solver) -> f64 {
    let p = &solver.particles;
    let r = solver.params().particle_radius;
    let (fluid, labels, largest) = largest_part(solver);
    let (lo, hi) = fluid
        .iter()
        .zip(&labels)
        .filter(|(_, l)| Some(**l) == largest)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), (&i, _)| {
            (lo.min(p.x[i].x), hi.max(p.x[i].x))
        });
    if lo > hi { 0.0 } else { 0.5 * (hi - lo) + r }
}

/// The fluid particles, their part labels, and the label of the part with the most mass.
fn largest_part(solver: &Solver) -> (Vec<usize>, Vec<usize>, Option<usize>) {
    let p = &solver.particles;
    let fluid: Vec<usize> = (0..p.len())
        .filter(|&i| p.phase[i] == Phase::Fluid)
        .collect();
    let x: Vec<_> = fluid.iter().map(|&i| p.x[i]).collect();
    let labels = crate::metrics::splat::clusters(&x, solver.kernel().support_radius());
    let mut mass: BTreeMap<usize, f64> = BTreeMap::new();
    for (k, &i) in fluid.iter().enumerate() {
        *mass.entry(labels[k]).or_default() += p.mass[i];
    }
    // The first of equal masses (BTreeMap order: deterministic).
    let largest = mass
        .iter()
        .fold(None, |best: Option<(usize, f64)>, (&l, &m)| match best {
            Some((_, bm)) if bm >= m => best,
            _ => Some((l, m)),
        })
        .map(|(l, _)| l);
    (fluid, labels, largest)
}

/// The sheet as set up: its centre, thickness h (z extent) and width (y extent) \[m\]
/// (`fluid[0]`, a block; validated).
#[derive(Clone, Copy, Debug)]
pub struct Sheet {
    centre: splat_solver::Vec3,
    thickness: f64,
    width: f64,
}

impl Sheet {
    /// The case's sheet (None without a block).
    pub fn of(case: &Case) -> Option<Self> {
        let Some(FluidBody::Block { min, max, .. }) = case.fluid.first() else {
            return None;
        };
        Some(Self {
            centre: splat_solver::Vec3::new(
                0.5 * (min[0] + max[0]),
                0.5 * (min[1] + max[1]),
                0.5 * (min[2] + max[2]),
            ),
            thickness: max[2] - min[2],
            width: max[1] - min[1],
        })
    }

    /// x momentum of one half of the fluid, toward the centre counted negative: half of
    /// sum m v_x sign(x - x_centre) \[kg m/s\]. Culick's balance: it falls by 2 sigma per
    /// unit width and second, whatever the rim's shape and the capillary waves ahead of it,
    /// as the still film at the centre carries that tension and nothing else. The edge
    /// speed is no such invariant: the edge trails the rim's centre of mass by the growing
    /// rim's radius, d/dt sqrt(h v t / pi), 8 to 14 % of Culick's speed in the
    /// verification sheets.
    pub fn half_momentum(&self, solver: &Solver) -> f64 {
        let p = &solver.particles;
        0.5 * (0..p.len())
            .filter(|&i| p.phase[i] == Phase::Fluid)
            .map(|i| p.mass[i] * p.v[i].x * (p.x[i].x - self.centre.x).signum())
            .sum::<f64>()
    }
}

/// Culick's speed sqrt(2 sigma / (rho h)) for the case's sheet \[m/s\] (`fluid[0]`, a block
/// whose z extent is h; validated).
pub fn culick_speed(case: &Case) -> Option<f64> {
    let (sheet, m) = (Sheet::of(case)?, case.materials.first()?);
    Some((2.0 * m.surface_tension / (m.density * sheet.thickness)).sqrt())
}

/// Least-squares slope of `samples` (t, y) with t >= `from` \[y/s\] (None below two).
pub fn slope_from(samples: &[(f64, f64)], from: f64) -> Option<f64> {
    let s: Vec<&(f64, f64)> = samples.iter().filter(|(t, _)| *t >= from).collect();
    if s.len() < 2 {
        return None;
    }
    let n = s.len() as f64;
    let (mt, my) = (
        s.iter().map(|p| p.0).sum::<f64>() / n,
        s.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let sxx: f64 = s.iter().map(|p| (p.0 - mt).powi(2)).sum();
    let sxy: f64 = s.iter().map(|p| (p.0 - mt) * (p.1 - my)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

/// The speed of the rim's centre \[m/s\] over the samples at t >= `from`, from the edge
/// series (t, half length L) of a sheet `thickness` h thick: the rim holds the film it has
/// swept, h (L(0) - L) per unit width, in a circle of radius r = sqrt(h (L(0) - L) / pi),
/// and its centre lies r inside the edge, so it runs at the fall of L - r (Culick's
/// picture). The edge alone trails it by dr/dt, 8 to 14 % of Culick's speed in the
/// verification sheets. None below two samples.
pub fn rim_speed(edge: &[(f64, f64)], thickness: f64, from: f64) -> Option<f64> {
    let l0 = edge.first()?.1;
    let centre: Vec<(f64, f64)> = edge
        .iter()
        .map(|&(t, l)| {
            let swept = (l0 - l).max(0.0);
            (t, l - (thickness * swept / std::f64::consts::PI).sqrt())
        })
        .collect();
    slope_from(&centre, from).map(|s| -s)
}

/// The end-of-run metrics, each from the run's second half: `retraction_speed`, the half
/// length's fall per second, `retraction_speed_culick`, `retraction_speed_error`
/// (relative); `rim_speed`, the fall of the rim's centre (`rim_speed()`), and
/// `rim_speed_error` (relative to Culick's); `rim_pull`, the half's momentum loss per
/// second per unit width over 2 sigma ([`Sheet::half_momentum`]), and `rim_pull_error` =
/// |rim_pull - 1|; and `sheet_largest_fraction`, the mass share of the largest part of
/// the fluid whose particles lie within one support radius of each other. `edge` and
/// `momentum` are the series (t, half length) and (t, half momentum).
pub fn sheet_retraction(
    case: &Case,
    solver: &Solver,
    edge: &[(f64, f64)],
    momentum: &[(f64, f64)],
    metrics: &mut BTreeMap<String, f64>,
) {
    let culick = culick_speed(case);
    let from = 0.5 * case.end_time;
    let speed = slope_from(edge, from).map(|s| -s);
    if let Some(v) = culick {
        metrics.insert("retraction_speed_culick".into(), v);
    }
    if let Some(s) = speed {
        metrics.insert("retraction_speed".into(), s);
        if let Some(v) = culick {
            metrics.insert("retraction_speed_error".into(), (s / v - 1.0).abs());
        }
    }
    let sheet = Sheet::of(case);
    let rim = sheet.and_then(|sheet| rim_speed(edge, sheet.thickness, from));
    if let Some(s) = rim {
        metrics.insert("rim_speed".into(), s);
        if let Some(v) = culick {
            metrics.insert("rim_speed_error".into(), (s / v - 1.0).abs());
        }
    }
    let sigma = case.materials.first().map(|m| m.surface_tension);
    if let (Some(sheet), Some(sigma), Some(dp)) = (sheet, sigma, slope_from(momentum, from)) {
        let pull = -dp / (2.0 * sigma * sheet.width);
        metrics.insert("rim_pull".into(), pull);
        metrics.insert("rim_pull_error".into(), (pull - 1.0).abs());
    }
    let p = &solver.particles;
    let (fluid, labels, largest) = largest_part(solver);
    let (mut total, mut part) = (0.0, 0.0);
    for (&i, &l) in fluid.iter().zip(&labels) {
        total += p.mass[i];
        if Some(l) == largest {
            part += p.mass[i];
        }
    }
    if total > 0.0 {
        metrics.insert("sheet_largest_fraction".into(), part / total);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slope_of_a_line_over_the_second_half() {
        let s: Vec<(f64, f64)> = (0..11)
            .map(|k| {
                let t = k as f64 * 0.1;
                // A start at rest, then a steady fall at 2 per second.
                (t, if t < 0.5 { 3.0 } else { 3.0 - 2.0 * (t - 0.5) })
            })
            .collect();
        assert!((slope_from(&s, 0.5).unwrap() + 2.0).abs() < 1e-12);
        assert_eq!(slope_from(&s[..1], 0.0), None);
    }

    /// A rim whose centre runs at v, its edge r = sqrt(h v t / pi) ahead of it: the rim
    /// speed reads v, where the edge's own fall is slower by dr/dt.
    #[test]
    fn rim_speed_adds_the_growing_radius_to_the_edge() {
        let (v, h, l0) = (0.7, 0.004, 0.06);
        let s: Vec<(f64, f64)> = (0..31)
            .map(|k| {
                let t = k as f64 * 1e-3;
                // L - r = l0 - v t with r = a u, u^2 = l0 - L, a = sqrt(h / pi):
                // u^2 + a u - v t = 0.
                let a = (h / std::f64::consts::PI).sqrt();
                let u = 0.5 * (-a + (a * a + 4.0 * v * t).sqrt());
                (t, l0 - u * u)
            })
            .collect();
        let rim = rim_speed(&s, h, 0.015).unwrap();
        assert!((rim / v - 1.0).abs() < 1e-6, "rim speed {rim}");
        let edge = -slope_from(&s, 0.015).unwrap();
        assert!(edge < 0.93 * v, "edge {edge}");
    }
}
