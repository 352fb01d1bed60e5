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

/// The inverse of a symmetric 3x3 diagonal block, by its six distinct entries (48 B per
/// row instead of 72): (0,0), (0,1), (0,2), (1,1), (1,2), (2,2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SymBlock([f64; 6]);

impl SymBlock {
    /// The upper triangle of `m`, which must be symmetric (its lower triangle is not read).
    #[inline]
    pub fn from_upper(m: &Matrix3<f64>) -> Self {
        Self([m.m11, m.m12, m.m13, m.m22, m.m23, m.m33])
    }

    /// The full matrix.
    pub fn matrix(&self) -> Matrix3<f64> {
        let [a, b, c, d, e, f] = self.0;
        Matrix3::new(a, b, c, b, d, e, c, e, f)
    }

    /// M v, summed column by column as nalgebra's `Matrix3 * Vector3` does (bitwise its
    /// product with the full matrix).
    #[inline(always)]
    pub fn mul(&self, v: &Vec3) -> Vec3 {
        let [a, b, c, d, e, f] = self.0;
        Vec3::new(
            a * v.x + b * v.y + c * v.z,
            b * v.x + d * v.y + e * v.z,
            c * v.x + e * v.y + f * v.z,
        )
    }
}

/// Reusable work vectors: the residual (which takes the right-hand side first), the search
/// direction and the product. The preconditioned residual z = M^-1 r is recomputed where it
/// is read rather than stored (a 3x3 product per row, one vector less).
#[derive(Default, Debug)]
pub struct CgScratch {
    r: Vec<Vec3>,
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
    inv_diag: &[SymBlock],
    b: &[Vec3],
    x: &mut [Vec3],
    params: &CgParams,
    s: &mut CgScratch,
) -> CgInfo {
    let (r, q) = s.rhs_and_product(b.len());
    r.copy_from_slice(b);
    apply(x, q);
    solve_prepared(apply, inv_diag, x, params, s)
}

impl CgScratch {
    /// Work vectors made of three buffers (of any length and contents).
    pub fn from_buffers([r, p, q]: [Vec<Vec3>; 3]) -> Self {
        Self { r, p, q }
    }

    /// The three buffers back.
    pub fn into_buffers(self) -> [Vec<Vec3>; 3] {
        [self.r, self.p, self.q]
    }

    /// The buffers [`solve_prepared`] reads, `n` long: the right-hand side b, then A x of
    /// the initial guess (a caller that builds the preconditioner in the same pass as the
    /// product saves one product).
    pub fn rhs_and_product(&mut self, n: usize) -> (&mut [Vec3], &mut [Vec3]) {
        for v in [&mut self.r, &mut self.p, &mut self.q] {
            crate::buffer::resize_exact(v, n, Vec3::zeros());
        }
        (&mut self.r, &mut self.q)
    }
}

/// Like [`solve`], with b and A x of the initial guess already in
/// [`CgScratch::rhs_and_product`].
pub fn solve_prepared(
    apply: impl Fn(&[Vec3], &mut [Vec3]),
    inv_diag: &[SymBlock],
    x: &mut [Vec3],
    params: &CgParams,
    s: &mut CgScratch,
) -> CgInfo {
    let n = x.len();
    assert!(
        s.r.len() == n && s.q.len() == n && inv_diag.len() == n,
        "CgScratch::rhs_and_product was not sized for this system"
    );
    let b_norm = dot(&s.r, &s.r).sqrt();
    if b_norm == 0.0 {
        x.iter_mut().for_each(|v| *v = Vec3::zeros());
        return CgInfo {
            iterations: 0,
            residual: 0.0,
            converged: true,
        };
    }
    // r = b - A x0; p = z = M^-1 r; (r . z, r . r) summed in the same pass.
    let (mut rz, rr) = {
        let q = &s.q;
        par::for_each2_sum2(&mut s.r, &mut s.p, |i, r, p| {
            *r -= q[i];
            *p = inv_diag[i].mul(r);
            (r.dot(p), r.dot(r))
        })
    };
    let mut residual = rr.sqrt() / b_norm;
    let mut it = 0;
    while residual > params.tolerance && it < params.max_iterations {
        apply(&s.p, &mut s.q);
        let pq = dot(&s.p, &s.q);
        if pq <= 0.0 {
            break;
        }
        let alpha = rz / pq;
        // x += alpha p and r -= alpha q, with the new (r . z, r . r), in one pass.
        let (rz_new, rr) = {
            let (p, q) = (&s.p, &s.q);
            par::for_each2_sum2(x, &mut s.r, |i, xi, r| {
                *xi += p[i] * alpha;
                *r -= q[i] * alpha;
                (r.dot(&inv_diag[i].mul(r)), r.dot(r))
            })
        };
        let beta = rz_new / rz;
        rz = rz_new;
        {
            let r = &s.r;
            par::for_each(&mut s.p, |i, p| *p = inv_diag[i].mul(&r[i]) + *p * beta);
        }
        residual = rr.sqrt() / b_norm;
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

    /// The stored inverse of a symmetric block and its product are bitwise nalgebra's full
    /// inverse and product (Weiler 2018's CG results do not change with the storage).
    #[test]
    fn symmetric_blocks_are_bitwise_the_full_matrix() {
        let mut rng = crate::rng::SplitMix64(7);
        for _ in 0..10_000 {
            let mut u = || rng.unit() * 2.0 - 1.0;
            let (d, e) = (Vec3::new(u(), u(), u()), Vec3::new(u(), u(), u()));
            // A mass block minus two pair terms c d d^T, as Weiler's diagonal blocks are.
            let m = Matrix3::identity() * (1.0 + u().abs())
                - d * d.transpose() * u().abs()
                - e * e.transpose() * u().abs();
            let inv = m.try_inverse().expect("regular");
            assert_eq!(inv, inv.transpose(), "inverse not bitwise symmetric: {m}");
            let s = SymBlock::from_upper(&inv);
            assert_eq!(s.matrix(), inv);
            let v = Vec3::new(u(), u(), u());
            assert_eq!(s.mul(&v), inv * v);
        }
    }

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
        let inv = vec![SymBlock::from_upper(&(Matrix3::identity() / 3.0)); n];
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
