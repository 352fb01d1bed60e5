//! Matrix-free conjugate gradient for symmetric positive definite block systems.
//!
//! The unknown is one 3-vector per particle. The caller supplies y = A x and the inverse of
//! each particle's 3x3 diagonal block (block-Jacobi preconditioner). Reductions go through
//! [`crate::par`], so iterates are bitwise independent of the thread count.

use crate::Vec3;
use crate::par;
use nalgebra::Matrix3;

/// Stopping rule and cap.
#[derive(Clone, Copy, Debug)]
pub struct CgParams {
    /// Relative residual |b - A x| / |b| at which to stop [-].
    pub tolerance: f64,
    /// Iteration cap.
    pub max_iterations: u32,
}

impl Default for CgParams {
    fn default() -> Self {
        Self {
            tolerance: 1e-6,
            max_iterations: 100,
        }
    }
}

/// What the solve achieved.
#[derive(Clone, Copy, Debug, Default)]
pub struct CgInfo {
    /// Iterations done.
    pub iterations: u32,
    /// Final relative residual.
    pub residual: f64,
    /// Whether the tolerance was met.
    pub converged: bool,
}

/// Reusable work vectors.
#[derive(Default, Debug)]
pub struct CgScratch {
    r: Vec<Vec3>,
    z: Vec<Vec3>,
    p: Vec<Vec3>,
    q: Vec<Vec3>,
}

fn dot(a: &[Vec3], b: &[Vec3]) -> f64 {
    par::sum(a.len(), |i| a[i].dot(&b[i]))
}

/// Solves A x = b by preconditioned CG from the initial guess in `x`.
/// `apply(x, y)` must write y = A x; `inv_diag[i]` is the inverse of block (i, i).
pub fn solve(
    apply: impl Fn(&[Vec3], &mut [Vec3]),
    inv_diag: &[Matrix3<f64>],
    b: &[Vec3],
    x: &mut [Vec3],
    params: &CgParams,
    s: &mut CgScratch,
) -> CgInfo {
    apply(x, s.product(b.len()));
    solve_from_product(apply, inv_diag, b, x, params, s)
}

impl CgScratch {
    /// The buffer that [`solve_from_product`] reads as A x of the initial guess (`n` long).
    pub fn product(&mut self, n: usize) -> &mut [Vec3] {
        for v in [&mut self.r, &mut self.z, &mut self.p, &mut self.q] {
            crate::buffer::resize_exact(v, n, Vec3::zeros());
        }
        &mut self.q
    }
}

/// Like [`solve`], with A x of the initial guess already in `s.product(n)` (a caller that
/// builds the preconditioner in the same pass saves one product).
pub fn solve_from_product(
    apply: impl Fn(&[Vec3], &mut [Vec3]),
    inv_diag: &[Matrix3<f64>],
    b: &[Vec3],
    x: &mut [Vec3],
    params: &CgParams,
    s: &mut CgScratch,
) -> CgInfo {
    let n = b.len();
    assert_eq!(
        s.q.len(),
        n,
        "CgScratch::product was not sized for this system"
    );
    let b_norm = dot(b, b).sqrt();
    if b_norm == 0.0 {
        x.iter_mut().for_each(|v| *v = Vec3::zeros());
        return CgInfo {
            iterations: 0,
            residual: 0.0,
            converged: true,
        };
    }
    {
        let q = &s.q;
        par::for_each(&mut s.r, |i, r| *r = b[i] - q[i]);
    }
    {
        let r = &s.r;
        par::for_each(&mut s.z, |i, z| *z = inv_diag[i] * r[i]);
    }
    s.p.copy_from_slice(&s.z);
    let mut rz = dot(&s.r, &s.z);
    let mut residual = dot(&s.r, &s.r).sqrt() / b_norm;
    let mut it = 0;
    while residual > params.tolerance && it < params.max_iterations {
        apply(&s.p, &mut s.q);
        let pq = dot(&s.p, &s.q);
        if pq <= 0.0 {
            break;
        }
        let alpha = rz / pq;
        {
            let p = &s.p;
            par::for_each(x, |i, xi| *xi += p[i] * alpha);
        }
        {
            let q = &s.q;
            par::for_each(&mut s.r, |i, r| *r -= q[i] * alpha);
        }
        {
            let r = &s.r;
            par::for_each(&mut s.z, |i, z| *z = inv_diag[i] * r[i]);
        }
        let rz_new = dot(&s.r, &s.z);
        let beta = rz_new / rz;
        rz = rz_new;
        {
            let z = &s.z;
            par::for_each(&mut s.p, |i, p| *p = z[i] + *p * beta);
        }
        residual = dot(&s.r, &s.r).sqrt() / b_norm;
        it += 1;
    }
    CgInfo {
        iterations: it,
        residual,
        converged: residual <= params.tolerance,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 1D chain of coupled 3-vectors: A = 2I on the diagonal blocks minus I to neighbours,
    /// plus I (SPD); solve against b = A x_true built from a known solution.
    #[test]
    fn solves_a_known_block_system() {
        let n = 200;
        let x_true: Vec<Vec3> = (0..n)
            .map(|i| {
                Vec3::new(
                    (i as f64).sin(),
                    (i as f64 * 0.3).cos(),
                    1.0 / (1.0 + i as f64),
                )
            })
            .collect();
        let apply = |x: &[Vec3], y: &mut [Vec3]| {
            for i in 0..x.len() {
                let mut v = x[i] * 3.0;
                if i > 0 {
                    v -= x[i - 1];
                }
                if i + 1 < x.len() {
                    v -= x[i + 1];
                }
                y[i] = v;
            }
        };
        let mut b = vec![Vec3::zeros(); n];
        apply(&x_true, &mut b);
        let inv = vec![Matrix3::identity() / 3.0; n];
        let mut x = vec![Vec3::zeros(); n];
        let info = solve(
            apply,
            &inv,
            &b,
            &mut x,
            &CgParams {
                tolerance: 1e-12,
                max_iterations: 500,
            },
            &mut CgScratch::default(),
        );
        assert!(info.converged, "{info:?}");
        let err = x
            .iter()
            .zip(&x_true)
            .map(|(a, b)| (a - b).norm())
            .fold(0.0, f64::max);
        assert!(err < 1e-10, "{err}");
    }
}
