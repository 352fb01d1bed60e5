//! Distances to a rough surface are distances to the surface itself: the same surface given
//! as height maps at three spacings (coarse to 50 times finer) gives the same wall sampling,
//! the same clearance verdicts and the same heights above it.

use splat_solver::Vec3;
use splat_solver::rough_surface::RoughSurface;
use splat_solver::sampling::HeightField;

/// Lattice spacing of the particles [m].
const S: f64 = 1e-6;

/// The surface: the bilinear interpolant of A sin(2 pi x / L + 0.3) sin(2 pi y / L + 0.7) on
/// nodes 0.5 S apart over [0, 12 S]^2, A = 0.93 S, L = 12 S (no lattice point on it). A map of spacing `d` (dividing 0.5 S) samples
/// it (exactly where its nodes include the coarse ones), plus (`teeth`) a sawtooth of
/// +-0.005 S alternating node by node along x: the same surface at the particles' scale,
/// but steep at the map's own (|grad h| = 1 at d = S / 100, where a slope taken at the map
/// spacing shrinks distances by up to 30 %).
fn map(d: f64, teeth: bool) -> RoughSurface {
    let k = 2.0 * std::f64::consts::PI / (12.0 * S);
    let coarse = HeightField {
        origin: [0.0, 0.0],
        spacing: [0.5 * S, 0.5 * S],
        heights: (0..25)
            .map(|j| {
                (0..25)
                    .map(|i| {
                        let (x, y) = (i as f64 * 0.5 * S, j as f64 * 0.5 * S);
                        0.93 * S * (k * x + 0.3).sin() * (k * y + 0.7).sin()
                    })
                    .collect()
            })
            .collect(),
    };
    // The finer maps' nodes sit a quarter of their spacing off the lattice's columns.
    let o = if teeth { -0.25 * d } else { 0.0 };
    let n = (12.0 * S / d).round() as usize + 2;
    let h = |i: usize, j: usize| {
        let tooth = match (teeth, i.is_multiple_of(2)) {
            (false, _) => 0.0,
            (true, true) => 0.005 * S,
            (true, false) => -0.005 * S,
        };
        coarse.height(o + i as f64 * d, o + j as f64 * d) + tooth
    };
    RoughSurface::from_field(HeightField {
        origin: [o, o],
        spacing: [d, d],
        heights: (0..n).map(|j| (0..n).map(|i| h(i, j)).collect()).collect(),
    })
}

fn maps() -> [RoughSurface; 3] {
    [map(0.5 * S, false), map(0.1 * S, true), map(0.01 * S, true)]
}

#[test]
fn wall_sampling_does_not_depend_on_the_map_spacing() {
    let counts: Vec<usize> = maps()
        .iter()
        .map(|m| m.sample(S, 0.0, 3.0 * S, f64::NEG_INFINITY).len())
        .collect();
    for c in &counts[1..] {
        let dev = (*c as f64 / counts[0] as f64 - 1.0).abs();
        assert!(dev < 0.01, "wall particles {counts:?}");
    }
}

#[test]
fn clearance_and_heights_do_not_depend_on_the_map_spacing() {
    let m = maps();
    // Points at 0.3 to 4 spacings above the smooth surface, along its vertical.
    let smooth = |x: f64, y: f64| m[0].field.height(x, y);
    let mut worst: f64 = 0.0;
    for k in 0..200 {
        let (x, y) = (
            (2.0 + 8.0 * ((k * 37 % 200) as f64 / 200.0)) * S,
            (2.0 + 8.0 * ((k * 91 % 200) as f64 / 200.0)) * S,
        );
        let p = Vec3::new(x, y, smooth(x, y) + (0.3 + 3.7 * (k as f64 / 200.0)) * S);
        let phis: Vec<f64> = m.iter().map(|r| r.phi(&p, 8.0 * S)).collect();
        // The clearance verdict (fluid at least half a spacing clear of the solid).
        let clear: Vec<bool> = m.iter().map(|r| r.phi(&p, 0.5 * S) >= 0.5 * S).collect();
        let near_threshold = (phis[0] - 0.5 * S).abs() < 0.05 * S;
        if !near_threshold {
            assert!(
                clear.iter().all(|&c| c == clear[0]),
                "{p:?}: {clear:?} {phis:?}"
            );
        }
        for phi in &phis[1..] {
            worst = worst.max((phi - phis[0]).abs());
        }
    }
    assert!(
        worst < 0.1 * S,
        "heights differ by {:.3} spacings",
        worst / S
    );
}
