//! SPH smoothing kernels (stateless apart from their support radius).
//!
//! Convention: `h` is the *support radius* (the kernel vanishes for `r >= h`), as in
//! SPlisHSPlasH. splat uses `h = 4 r` for particles of radius `r` sampled on a lattice of
//! spacing `2 r`. Gradients are returned through [`Kernel::grad_factor`], the scalar
//! `(dW/dr) / r`, so that `grad_i W_ij = grad_factor(|x_ij|) * x_ij` with `x_ij = x_i - x_j`.

mod cubic_spline;
mod wendland_c2;

use crate::Vec3;

/// Which kernel function to use.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum KernelKind {
    /// Cubic B-spline (Monaghan & Lattanzio 1985), normalised for 3D.
    CubicSpline,
    /// Wendland C2 (Wendland 1995), normalised for 3D.
    WendlandC2,
}

/// A kernel of a given kind and support radius `h` \[m\], with its normalisation precomputed.
#[derive(Clone, Copy, Debug)]
pub struct Kernel {
    kind: KernelKind,
    h: f64,
    inv_h: f64,
    /// Normalisation of W [m^-3].
    norm: f64,
    /// Normalisation of the gradient factor [m^-5].
    grad_norm: f64,
}

impl Kernel {
    /// A kernel of `kind` with support radius `h` \[m\] (`h > 0`).
    pub fn new(kind: KernelKind, h: f64) -> Self {
        let (norm, grad_norm) = match kind {
            KernelKind::CubicSpline => cubic_spline::norms(h),
            KernelKind::WendlandC2 => wendland_c2::norms(h),
        };
        Self {
            kind,
            h,
            inv_h: 1.0 / h,
            norm,
            grad_norm,
        }
    }

    /// The kernel kind.
    pub fn kind(&self) -> KernelKind {
        self.kind
    }

    /// Support radius h \[m\].
    pub fn support_radius(&self) -> f64 {
        self.h
    }

    /// W(r) [m^-3] for a distance r >= 0 \[m\].
    #[inline(always)]
    pub fn w(&self, r: f64) -> f64 {
        if r >= self.h {
            return 0.0;
        }
        let q = r * self.inv_h;
        match self.kind {
            KernelKind::CubicSpline => self.norm * cubic_spline::shape(q),
            KernelKind::WendlandC2 => self.norm * wendland_c2::shape(q),
        }
    }

    /// (W(r), (dW/dr)/r) for 0 <= r < h, bitwise the values of [`Kernel::w`] and
    /// [`Kernel::grad_factor`], in one evaluation.
    #[inline(always)]
    pub fn pair(&self, r: f64) -> (f64, f64) {
        if r >= self.h {
            return (0.0, 0.0);
        }
        let q = r * self.inv_h;
        let (w, g) = match self.kind {
            KernelKind::CubicSpline => cubic_spline::shape_and_grad(q),
            KernelKind::WendlandC2 => wendland_c2::shape_and_grad(q),
        };
        (self.norm * w, self.grad_norm * g)
    }

    /// `pair(sqrt(r2[k]))` into `(w[k], gf[k])` for every k, bitwise (sqrt and division
    /// are exact in IEEE arithmetic, and the branches become selects): one loop without
    /// branches that the compiler vectorises, so the square roots and the cubic spline's
    /// divisions run four to a vector instruction instead of queueing one by one on the
    /// divider (the neighbour search's kernel evaluations).
    #[inline]
    pub fn pairs_of_squares(&self, r2: &[f64], w: &mut [f64], gf: &mut [f64]) {
        let n = r2.len().min(w.len()).min(gf.len());
        let (r2, w, gf) = (&r2[..n], &mut w[..n], &mut gf[..n]);
        let (h, inv_h, norm, grad_norm) = (self.h, self.inv_h, self.norm, self.grad_norm);
        match self.kind {
            KernelKind::CubicSpline => {
                for ((&r2, w), gf) in r2.iter().zip(w.iter_mut()).zip(gf.iter_mut()) {
                    let r = r2.sqrt();
                    let q = r * inv_h;
                    let a = 1.0 - q;
                    let (w_in, g_in) = (6.0 * q * q * (q - 1.0) + 1.0, 3.0 * q - 2.0);
                    let (w_out, g_out) = (2.0 * a * a * a, -a * a / q);
                    let inner = q <= 0.5;
                    let inside = r < h && q < 1.0;
                    let (ws, gs) = (
                        if inner { w_in } else { w_out },
                        if inner { g_in } else { g_out },
                    );
                    *w = if inside { norm * ws } else { 0.0 };
                    *gf = if inside { grad_norm * gs } else { 0.0 };
                }
            }
            KernelKind::WendlandC2 => {
                for ((&r2, w), gf) in r2.iter().zip(w.iter_mut()).zip(gf.iter_mut()) {
                    (*w, *gf) = self.pair(r2.sqrt());
                }
            }
        }
    }

    /// `w(sqrt(r2[k]))` into `w[k]` for every k, bitwise the W of
    /// [`Kernel::pairs_of_squares`] (and of [`Kernel::w`]), vectorised as it is: the stages
    /// that need W_ij recompute it from the pair distances the lists were built for.
    #[inline]
    pub fn w_of_squares(&self, r2: &[f64], w: &mut [f64]) {
        let n = r2.len().min(w.len());
        let (r2, w) = (&r2[..n], &mut w[..n]);
        let (h, inv_h, norm) = (self.h, self.inv_h, self.norm);
        match self.kind {
            KernelKind::CubicSpline => {
                for (&r2, w) in r2.iter().zip(w.iter_mut()) {
                    // The expressions of `pairs_of_squares`, W alone.
                    let r = r2.sqrt();
                    let q = r * inv_h;
                    let a = 1.0 - q;
                    let (w_in, w_out) = (6.0 * q * q * (q - 1.0) + 1.0, 2.0 * a * a * a);
                    let ws = if q <= 0.5 { w_in } else { w_out };
                    *w = if r < h && q < 1.0 { norm * ws } else { 0.0 };
                }
            }
            KernelKind::WendlandC2 => {
                for (&r2, w) in r2.iter().zip(w.iter_mut()) {
                    *w = self.pair(r2.sqrt()).0;
                }
            }
        }
    }

    /// W(0) [m^-3].
    #[inline(always)]
    pub fn w_zero(&self) -> f64 {
        self.norm
    }

    /// (dW/dr)/r [m^-5] at distance r \[m\]; finite at r = 0 (its limit, or 0 where the limit
    /// diverges in direction only), zero for r >= h.
    #[inline(always)]
    pub fn grad_factor(&self, r: f64) -> f64 {
        if r >= self.h {
            return 0.0;
        }
        let q = r * self.inv_h;
        match self.kind {
            KernelKind::CubicSpline => self.grad_norm * cubic_spline::grad_shape(q),
            KernelKind::WendlandC2 => self.grad_norm * wendland_c2::grad_shape(q),
        }
    }

    /// grad_i W(x_i - x_j) [m^-4] for `xij = x_i - x_j`.
    #[inline(always)]
    pub fn grad(&self, xij: Vec3) -> Vec3 {
        xij * self.grad_factor(xij.norm())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gradient_factor_matches_finite_difference() {
        for kind in [KernelKind::CubicSpline, KernelKind::WendlandC2] {
            let k = Kernel::new(kind, 0.1);
            for i in 1..99 {
                let r = 0.001 * i as f64;
                let e = 1e-7;
                let fd = (k.w(r + e) - k.w(r - e)) / (2.0 * e);
                let an = k.grad_factor(r) * r;
                assert!(
                    (fd - an).abs() <= 1e-5 * k.w_zero() / 0.1,
                    "{kind:?} r={r} {fd} {an}"
                );
            }
            assert_eq!(k.w(0.1), 0.0);
            assert_eq!(k.grad_factor(0.1), 0.0);
            assert_eq!(k.w(0.2), 0.0);
        }
    }

    #[test]
    fn batch_pairs_are_bitwise_the_scalar_ones() {
        // h = 3.7: h * (1 / h) rounds below 1, so r = h is caught only by the test on r.
        for (kind, h) in [
            (KernelKind::CubicSpline, 0.1),
            (KernelKind::CubicSpline, 3.7),
            (KernelKind::WendlandC2, 0.1),
        ] {
            let k = Kernel::new(kind, h);
            // Squares of distances across both branches, the branch point, the support (and
            // just past it) and self (0).
            let mut r2: Vec<f64> = (0..=1100).map(|i| (1e-3 * h * i as f64).powi(2)).collect();
            r2.extend([0.0, (0.5 * h).powi(2), h * h, (h * h).next_up()]);
            let (mut w, mut gf) = (vec![f64::NAN; r2.len()], vec![f64::NAN; r2.len()]);
            k.pairs_of_squares(&r2, &mut w, &mut gf);
            // W alone, as the stages that read it recompute it.
            let mut w_only = vec![f64::NAN; r2.len()];
            k.w_of_squares(&r2, &mut w_only);
            for (m, &s) in r2.iter().enumerate() {
                let (ws, gs) = k.pair(s.sqrt());
                assert_eq!(w[m].to_bits(), ws.to_bits(), "{kind:?} h={h} W at r2={s}");
                assert_eq!(
                    w_only[m].to_bits(),
                    ws.to_bits(),
                    "{kind:?} h={h} W alone at {s}"
                );
                assert_eq!(gf[m].to_bits(), gs.to_bits(), "{kind:?} h={h} gf at r2={s}");
            }
        }
    }
}
