//! Cubic B-spline kernel in 3D with support radius h.
//!
//! J.J. Monaghan and J.C. Lattanzio, "A refined particle method for astrophysical problems",
//! Astronomy and Astrophysics 149 (1985) 135-143. Written in the support-radius form used by
//! SPlisHSPlasH: W(q) = 8/(pi h^3) * {6q^3 - 6q^2 + 1 (q <= 1/2); 2(1-q)^3 (q <= 1)}, q = r/h.

use std::f64::consts::PI;

/// (norm of W, norm of (dW/dr)/r).
pub(super) fn norms(h: f64) -> (f64, f64) {
    let h3 = h * h * h;
    (8.0 / (PI * h3), 48.0 / (PI * h3 * h * h))
}

/// W / norm as a function of q = r/h.
#[inline(always)]
pub(super) fn shape(q: f64) -> f64 {
    if q <= 0.5 {
        6.0 * q * q * (q - 1.0) + 1.0
    } else if q < 1.0 {
        let a = 1.0 - q;
        2.0 * a * a * a
    } else {
        0.0
    }
}

/// ((dW/dr)/r) / grad_norm as a function of q: dW/dq = 8/(pi h^3) * 6 * {3q^2 - 2q; -(1-q)^2}.
#[inline(always)]
pub(super) fn grad_shape(q: f64) -> f64 {
    if q <= 0.5 {
        3.0 * q - 2.0
    } else if q < 1.0 {
        let a = 1.0 - q;
        -a * a / q
    } else {
        0.0
    }
}

/// (shape, grad_shape) in one evaluation (the neighbour search's pair evaluation).
#[inline(always)]
pub(super) fn shape_and_grad(q: f64) -> (f64, f64) {
    if q <= 0.5 {
        (6.0 * q * q * (q - 1.0) + 1.0, 3.0 * q - 2.0)
    } else if q < 1.0 {
        let a = 1.0 - q;
        (2.0 * a * a * a, -a * a / q)
    } else {
        (0.0, 0.0)
    }
}
