//! Property tests of the SPH kernels (`splat_solver::kernel`), for both kernel kinds and
//! support radii h drawn log-uniformly from [1e-7, 10] m.
//!
//! Conventions (see `kernel/mod.rs`): h is the support radius, W = 0 for r >= h,
//! `grad_factor(r) = (dW/dr) / r`, `grad_i W_ij = grad_factor(|x_ij|) x_ij`, x_ij = x_i - x_j.
//! splat samples particles of radius r on a lattice of spacing 2r with h = 4r, i.e. lattice
//! spacing s = h/2 and lattice volume V = s^3.

use nalgebra::{Matrix3, Rotation3};
use proptest::prelude::*;
use proptest::test_runner::Config;
use splat_solver::Vec3;
use splat_solver::kernel::{Kernel, KernelKind};
use std::f64::consts::PI;

const KINDS: [KernelKind; 2] = [KernelKind::CubicSpline, KernelKind::WendlandC2];

fn config(cases: u32) -> Config {
    Config {
        cases,
        // Do not write `*.proptest-regressions` files next to the tests.
        failure_persistence: None,
        ..Config::default()
    }
}

/// Support radius, log-uniform in [1e-7, 10].
fn support_radius() -> impl Strategy<Value = f64> {
    (-7.0f64..=1.0).prop_map(|e| 10f64.powf(e))
}

fn kind() -> impl Strategy<Value = KernelKind> {
    prop_oneof![Just(KernelKind::CubicSpline), Just(KernelKind::WendlandC2)]
}

/// Unit vector from two uniform numbers (uniform on the sphere).
fn unit(u: f64, v: f64) -> Vec3 {
    let z = 2.0 * u - 1.0;
    let phi = 2.0 * PI * v;
    let s = (1.0 - z * z).max(0.0).sqrt();
    Vec3::new(s * phi.cos(), s * phi.sin(), z)
}

/// Gauss-Legendre nodes and weights on [-1, 1] (Newton iteration on P_n).
fn gauss_legendre(n: usize) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        // Chebyshev-like initial guess for the i-th root.
        let mut x = (PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 0.0;
        for _ in 0..100 {
            // P_n(x) and P_n'(x) by the three-term recurrence.
            let (mut p0, mut p1) = (1.0, x);
            for k in 2..=n {
                let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            dp = n as f64 * (x * p1 - p0) / (x * x - 1.0);
            let dx = p1 / dp;
            x -= dx;
            if dx.abs() < 1e-16 {
                break;
            }
        }
        out.push((x, 2.0 / ((1.0 - x * x) * dp * dp)));
    }
    out
}

/// Integral of f over [a, b] by n-point Gauss-Legendre.
fn quad(f: impl Fn(f64) -> f64, a: f64, b: f64, nodes: &[(f64, f64)]) -> f64 {
    let (c, m) = (0.5 * (a + b), 0.5 * (b - a));
    nodes.iter().map(|&(x, w)| w * f(c + m * x)).sum::<f64>() * m
}

#[test]
fn gauss_legendre_nodes_are_exact_for_polynomials() {
    let nodes = gauss_legendre(12);
    let s: f64 = nodes.iter().map(|n| n.1).sum();
    assert!((s - 2.0).abs() < 1e-14);
    // Exact up to degree 23.
    for d in 0..=23 {
        let exact = if d % 2 == 0 {
            2.0 / (d as f64 + 1.0)
        } else {
            0.0
        };
        let got = quad(|x| x.powi(d), -1.0, 1.0, &nodes);
        assert!((got - exact).abs() < 1e-14, "degree {d}: {got} vs {exact}");
    }
}

proptest! {
    #![proptest_config(config(256))]

    /// The integral of W over R^3, 4 pi int_0^h r^2 W(r) dr, is 1. 12-point Gauss-Legendre
    /// per polynomial piece (pieces split at q = 1/2 for the cubic spline) is exact here.
    #[test]
    fn kernel_integrates_to_one(h in support_radius(), kind in kind()) {
        let k = Kernel::new(kind, h);
        prop_assert_eq!(k.support_radius(), h);
        prop_assert_eq!(k.kind(), kind);
        let nodes = gauss_legendre(12);
        let f = |r: f64| 4.0 * PI * r * r * k.w(r);
        let integral = match kind {
            KernelKind::CubicSpline => quad(f, 0.0, 0.5 * h, &nodes) + quad(f, 0.5 * h, h, &nodes),
            KernelKind::WendlandC2 => quad(f, 0.0, h, &nodes),
        };
        prop_assert!((integral - 1.0).abs() <= 1e-6, "{:?} h={} integral={}", kind, h, integral);
    }

    /// grad W(x) = -grad W(-x), and grad(x) = grad_factor(|x|) x.
    #[test]
    fn gradient_is_antisymmetric(
        h in support_radius(),
        kind in kind(),
        u in 0.0f64..1.0,
        v in 0.0f64..1.0,
        t in 0.0f64..1.2,
    ) {
        let k = Kernel::new(kind, h);
        let x = unit(u, v) * (t * h);
        let g = k.grad(x);
        let gm = k.grad(-x);
        for c in 0..3 {
            prop_assert!(g[c] == -gm[c], "{:?} h={} x={:?}: {:?} vs {:?}", kind, h, x, g, gm);
        }
        let expected = x * k.grad_factor(x.norm());
        prop_assert!((g - expected).norm() <= 1e-12 * expected.norm(), "{:?} {:?}", g, expected);
        // The gradient points towards the centre (W decreases outwards).
        prop_assert!(g.dot(&x) <= 0.0);
    }

    /// Inside the support: W > 0, grad_factor < 0, W non-increasing in r;
    /// at r = 0: W = w_zero() and a finite negative grad_factor.
    #[test]
    fn kernel_is_positive_and_decreasing_inside_support(
        h in support_radius(),
        kind in kind(),
        t in 1e-9f64..(1.0 - 1e-9),
        dt in 0.0f64..1e-3,
    ) {
        let k = Kernel::new(kind, h);
        let r = t * h;
        prop_assert!(r > 0.0 && r < h);
        prop_assert!(k.w(r) > 0.0, "{:?} h={} r={} W={}", kind, h, r, k.w(r));
        prop_assert!(k.grad_factor(r) < 0.0, "{:?} h={} r={} gf={}", kind, h, r, k.grad_factor(r));
        prop_assert!(k.w(r) <= k.w(0.0));
        prop_assert!(k.w((t + dt).min(1.0) * h) <= k.w(r));
        prop_assert_eq!(k.w(0.0), k.w_zero());
        prop_assert!(k.w_zero() > 0.0);
        let g0 = k.grad_factor(0.0);
        prop_assert!(g0.is_finite() && g0 < 0.0);
    }

    /// Outside the support, r >= h: W and grad_factor are exactly 0 (documented contract,
    /// and the neighbour search relies on it only through `r^2 < h^2`).
    #[test]
    fn kernel_vanishes_outside_support(
        h in support_radius(),
        kind in kind(),
        f in 1.0f64..100.0,
        ulps in 0u64..4,
    ) {
        let k = Kernel::new(kind, h);
        let mut edge = h;
        for _ in 0..ulps {
            edge = edge.next_up();
        }
        for r in [h, edge, f * h, h * 1e10, f64::INFINITY] {
            prop_assert!(r >= h);
            prop_assert!(k.w(r) == 0.0, "{:?} h={:e} r={:e}: W = {:e} (q = r * (1/h) = {:?})",
                kind, h, r, k.w(r), r * (1.0 / h));
            prop_assert!(k.grad_factor(r) == 0.0, "{:?} h={:e} r={:e}: grad_factor = {:e}",
                kind, h, r, k.grad_factor(r));
        }
    }

    /// grad_factor(r) r agrees with a central finite difference of W.
    #[test]
    fn gradient_factor_matches_finite_difference(
        h in support_radius(),
        kind in kind(),
        t in 0.01f64..0.99,
    ) {
        let k = Kernel::new(kind, h);
        let r = t * h;
        let e = 1e-6 * h;
        let fd = (k.w(r + e) - k.w(r - e)) / (2.0 * e);
        let an = k.grad_factor(r) * r;
        let scale = k.w_zero() / h;
        prop_assert!((fd - an).abs() <= 1e-5 * scale,
            "{:?} h={} r={}: fd={} analytic={} (scale {})", kind, h, r, fd, an, scale);
    }
}

/// Lattice sums at the lattice point x_i = 0 of a cubic lattice of spacing s = h / ratio
/// (optionally rotated about x_i): returns (sum_j V W_ij, sum_j V (x_i - x_j) (x) grad_i W_ij),
/// V = s^3, self term included in the first sum.
fn lattice_sums(k: &Kernel, ratio: i64, rot: &Rotation3<f64>) -> (f64, Matrix3<f64>) {
    let h = k.support_radius();
    let s = h / ratio as f64;
    let v = s * s * s;
    let n = ratio + 1;
    let mut sum = 0.0;
    let mut tensor = Matrix3::zeros();
    for a in -n..=n {
        for b in -n..=n {
            for c in -n..=n {
                let xj = rot * (Vec3::new(a as f64, b as f64, c as f64) * s);
                let xij = -xj; // x_i - x_j with x_i = 0
                sum += v * k.w(xij.norm());
                tensor += v * xij * k.grad(xij).transpose();
            }
        }
    }
    (sum, tensor)
}

fn check_lattice(
    k: &Kernel,
    ratio: i64,
    rot: &Rotation3<f64>,
    tol_sum: f64,
    tol_grad: f64,
) -> Result<(), TestCaseError> {
    let (sum, t) = lattice_sums(k, ratio, rot);
    prop_assert!(
        (sum - 1.0).abs() <= tol_sum,
        "{:?} h={} s=h/{}: sum V W = {}",
        k.kind(),
        k.support_radius(),
        ratio,
        sum
    );
    // sum_j V_j (x_i - x_j) (x) grad_i W_ij = -I. (With x_j - x_i in place of x_i - x_j the
    // sum is +I: grad_i W_ij = grad_factor x_ij with grad_factor < 0.)
    let dev = t + Matrix3::identity();
    for a in 0..3 {
        for b in 0..3 {
            prop_assert!(
                dev[(a, b)].abs() <= tol_grad,
                "{:?} h={} s=h/{}: sum V x_ij (x) grad W = {} (entry {},{} off -I by {})",
                k.kind(),
                k.support_radius(),
                ratio,
                t,
                a,
                b,
                dev[(a, b)]
            );
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(config(128))]

    /// splat's lattice, s = h/2 (spacing 2r, h = 4r), unrotated and randomly rotated about
    /// the evaluation point. Exact values (independent of h and of the rotation):
    ///   cubic spline:  sum V W = 0.99997, sum V x_ij (x) grad W = -1.0200 I;
    ///   Wendland C2:   sum V W = 1.03384, sum V x_ij (x) grad W = -0.9823 I.
    /// So the 1 % bound holds only for the cubic spline's zeroth moment; the tolerances below
    /// are the true lattice errors plus a margin (this is a property of the kernels on so
    /// coarse a lattice, not a bug in the code). See `kernel_lattice_sums_fine_lattice` for
    /// the 1 % bounds on a finer lattice.
    #[test]
    fn kernel_lattice_sums_splat_lattice(
        h in support_radius(),
        ax in -PI..PI, ay in -PI..PI, az in -PI..PI,
    ) {
        for kind in KINDS {
            let k = Kernel::new(kind, h);
            let (tol_sum, tol_grad) = match kind {
                KernelKind::CubicSpline => (0.01, 0.025),
                KernelKind::WendlandC2 => (0.04, 0.025),
            };
            check_lattice(&k, 2, &Rotation3::identity(), tol_sum, tol_grad)?;
            check_lattice(&k, 2, &Rotation3::from_euler_angles(ax, ay, az), tol_sum, tol_grad)?;
        }
    }

    /// On a finer lattice, s = h/4, both moments are within 1 % (in fact within 0.1 %).
    #[test]
    fn kernel_lattice_sums_fine_lattice(
        h in support_radius(),
        ax in -PI..PI, ay in -PI..PI, az in -PI..PI,
    ) {
        for kind in KINDS {
            let k = Kernel::new(kind, h);
            check_lattice(&k, 4, &Rotation3::identity(), 0.01, 0.01)?;
            check_lattice(&k, 4, &Rotation3::from_euler_angles(ax, ay, az), 0.01, 0.01)?;
        }
    }
}

/// Deterministic instance of `kernel_vanishes_outside_support` at realistic sizes
/// (particle radius 10 um / 5 um, h = 40 um / 20 um): 4e-5 * (1 / 4e-5) rounds to 1 - 2^-53,
/// so q = r * inv_h < 1 at r = h and W(h), grad_factor(h) come out non-zero (about 1e-49
/// W(0)). Also scans 10^5 values of h for r = h, h + 1 ulp, h + 2 ulps.
#[test]
fn kernel_vanishes_at_support_radius_realistic_h() {
    let mut bad = Vec::new();
    let mut count = [0usize; 3];
    let scan = (0..100_000).map(|i| 10f64.powf(-7.0 + 8.0 * i as f64 / 100_000.0));
    for h in [4e-5, 2e-5, 0.1, 0.04].into_iter().chain(scan) {
        for kind in KINDS {
            let k = Kernel::new(kind, h);
            for (u, r) in [h, h.next_up(), h.next_up().next_up()]
                .into_iter()
                .enumerate()
            {
                if k.w(r) != 0.0 || k.grad_factor(r) != 0.0 {
                    count[u] += 1;
                    if bad.len() < 6 {
                        bad.push(format!(
                            "{kind:?} h={h:e} r=h+{u}ulp: W={:e} grad_factor={:e}",
                            k.w(r),
                            k.grad_factor(r)
                        ));
                    }
                }
            }
        }
    }
    assert!(
        bad.is_empty(),
        "W or grad_factor non-zero at r >= h in {count:?} (r = h, h+1ulp, h+2ulp) of \
         200008 (h, kind) pairs, e.g.\n{}",
        bad.join("\n")
    );
}
