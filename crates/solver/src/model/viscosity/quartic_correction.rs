//! Direction weights that make Weiler 2018's viscous Laplacian exact for quadratic
//! velocity fields on the particle's actual neighbourhood (splat's own construction; no
//! paper).
//!
//! For a quadratic field the operator of `weiler2018` gives
//! a_a = -(d / 2) (mu / rho) sum_j g_j x^_a x^_b x^_c x^_d H_bcd, g_j = V_j G_ij r_ij^4,
//! G = gf / (r^2 + 0.01 h^2), and the continuum value mu / rho (lap v + 2 grad div v) needs
//! sum_j g_j x^x^x^x^ = -(2 / d) S (S_abcd = d_ab d_cd + d_ac d_bd + d_ad d_bc). On the
//! simple cubic lattice at support 2 spacings the shear component (x^2 z^2) is 0.698 of that
//! and the x^4 one 1.19: the lattice is strongly anisotropic, and planar shear flow comes out
//! 1.4 times too fast. Each pair term is therefore weighted by w_i(x^) = 1 + lambda_i . phi(x^)
//! with phi the 15 quartic monomials of the unit direction; lambda_i is the smallest
//! correction (ridge-regularised least change of the weights) with
//! sum_j g_j w_i(x^_j) phi(x^_j) = the 15 components of -(2 / d) S. The pair uses
//! (w_i + w_j) / 2, clamped to [0, W_MAX]: symmetric and along x_ij, so linear and angular
//! momentum stay conserved, and non-negative, so the implicit system stays SPD. Particles
//! whose support is deficient (free surfaces, free-slip walls: sum_j g_j below
//! `MIN_SUPPORT` of its full value) keep w = 1.

use crate::Vec3;
use nalgebra::{SMatrix, SVector};

/// Number of quartic monomials in 3D.
const N: usize = 15;
/// Ridge regularisation relative to the mean diagonal of the moment matrix: the lattice has
/// only 13 distinct pair directions (rank 12), so the exact fit is ill-conditioned under
/// small disorder (weights from -3 to 13 at 0.3 spacings of jitter). At 3e-3 the lattice
/// shear moment is 0.995 of its target and stays within 1 % on average under jitter.
const RIDGE: f64 = 3e-3;
/// Largest pair weight.
pub const W_MAX: f64 = 4.0;
/// Smallest support (sum_j g_j over its full value 3) that is corrected.
const MIN_SUPPORT: f64 = 0.9;

/// Exponents (a, b, c) of x^a y^b z^c, a + b + c = 4 (the order of `monomials`).
#[cfg(test)]
const EXPONENTS: [(u8, u8, u8); N] = [
    (4, 0, 0),
    (0, 4, 0),
    (0, 0, 4),
    (2, 2, 0),
    (2, 0, 2),
    (0, 2, 2),
    (3, 1, 0),
    (3, 0, 1),
    (1, 3, 0),
    (0, 3, 1),
    (1, 0, 3),
    (0, 1, 3),
    (2, 1, 1),
    (1, 2, 1),
    (1, 1, 2),
];

/// The 15 components of -(2 / d) S, d = 10, in the order of `EXPONENTS`.
const TARGET: [f64; N] = [
    -0.6, -0.6, -0.6, -0.2, -0.2, -0.2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
];

/// Quartic monomials of the unit vector along `d` (d != 0).
#[inline]
pub fn monomials(d: &Vec3) -> [f64; N] {
    let u = d / d.norm();
    let (x, y, z) = (u.x, u.y, u.z);
    let (x2, y2, z2) = (x * x, y * y, z * z);
    [
        x2 * x2,
        y2 * y2,
        z2 * z2,
        x2 * y2,
        x2 * z2,
        y2 * z2,
        x2 * x * y,
        x2 * x * z,
        x * y2 * y,
        y2 * y * z,
        x * z2 * z,
        y * z2 * z,
        x2 * y * z,
        x * y2 * z,
        x * y * z2,
    ]
}

/// lambda_i from the partners' (offset x_ij, g_j = V_j G_ij r_ij^4); zero (w = 1) for a
/// deficient support or a singular fit.
pub fn fit(partners: impl Iterator<Item = (Vec3, f64)>) -> [f64; N] {
    let mut a = SMatrix::<f64, N, N>::zeros();
    let mut m0 = SVector::<f64, N>::zeros();
    let mut s0 = 0.0;
    for (d, g) in partners {
        let phi = SVector::<f64, N>::from(monomials(&d));
        // -A is positive semidefinite (g < 0).
        a.ger(-g, &phi, &phi, 1.0);
        m0 += phi * g;
        s0 += g;
    }
    if s0 > -3.0 * MIN_SUPPORT {
        return [0.0; N];
    }
    let ridge = RIDGE * a.trace() / N as f64;
    for k in 0..N {
        a[(k, k)] += ridge;
    }
    // (-A + ridge I) lambda = -(t - m0).
    let rhs = m0 - SVector::<f64, N>::from(TARGET);
    match a.cholesky() {
        Some(c) => c.solve(&rhs).into(),
        None => [0.0; N],
    }
}

/// Weight 1 + lambda . phi(x^) of one particle's fit (unclamped).
#[inline]
pub fn weight(lambda: &[f64; N], phi: &[f64; N]) -> f64 {
    1.0 + lambda.iter().zip(phi).map(|(l, p)| l * p).sum::<f64>()
}

/// Pair weight from both particles' fits, clamped to [0, W_MAX]. Kept out of line so
/// that the uncorrected operator's pair loop stays small enough to inline (inlined, it made
/// the viscosity stage 2.8 times slower with the correction off).
#[inline(never)]
pub fn pair_weight(li: &[f64; N], lj: &[f64; N], d: &Vec3) -> f64 {
    let phi = monomials(d);
    (0.5 * (weight(li, &phi) + weight(lj, &phi))).clamp(0.0, W_MAX)
}

/// Weight of a one-sided (wall or frozen) partner, clamped to [0, W_MAX] (out of line,
/// as `pair_weight`).
#[inline(never)]
pub fn side_weight(li: &[f64; N], d: &Vec3) -> f64 {
    weight(li, &monomials(d)).clamp(0.0, W_MAX)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The exponent table and the monomials agree.
    #[test]
    fn monomials_follow_the_exponent_table() {
        let d = Vec3::new(0.3, -0.5, 0.7);
        let u = d / d.norm();
        for (m, &(a, b, c)) in monomials(&d).iter().zip(&EXPONENTS) {
            let want = u.x.powi(a as i32) * u.y.powi(b as i32) * u.z.powi(c as i32);
            assert!((m - want).abs() < 1e-15);
        }
    }
}
