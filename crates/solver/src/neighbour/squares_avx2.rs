//! The squared pair distances of one particle's listed neighbours with AVX2, four at a
//! time: each neighbour's x and y by one 16-byte load, z by one 8-byte load, transposed
//! into lanes; r^2 = (dx^2 + dy^2) + dz^2 as the search computes it (bitwise: the same
//! operations in the same order, no FMA). For the stages that recompute W_ij
//! ([`super::NeighbourLists::each_kernel`]).

use crate::Vec3;
use std::arch::x86_64::*;

/// `r2[k] = |xi - x[js[k]]|^2` for every k (non-periodic), bitwise the scalar
/// `(dx * dx + dy * dy) + dz * dz`, and the same for the last neighbour up to the next
/// multiple of four (so that the kernel loop that follows runs on whole vectors).
#[inline]
pub(super) fn squares(xi: &Vec3, x: &[Vec3], js: &[u32], r2: &mut [f64]) {
    let n = js.len();
    let Some(&last) = js.last() else { return };
    let r2 = &mut r2[..n.next_multiple_of(4)];
    // The tail's missing lanes repeat the last neighbour.
    let j = |k: usize| -> &Vec3 { &x[js.get(k).copied().unwrap_or(last) as usize] };
    // SAFETY: each pointer is that of a Vec3 of `x` (indexing checked it), three contiguous
    // f64: the 16-byte load reads its x and y, the 8-byte load its z. The store writes
    // r2[k..k + 4] with k + 4 <= r2.len(). AVX2 is compiled in (this module's cfg).
    unsafe {
        let (vx, vy, vz) = (
            _mm256_set1_pd(xi.x),
            _mm256_set1_pd(xi.y),
            _mm256_set1_pd(xi.z),
        );
        for k in (0..r2.len()).step_by(4) {
            let p = |l: usize| j(k + l).as_ptr();
            let (p0, p1, p2, p3) = (p(0), p(1), p(2), p(3));
            // (x0, y0, x2, y2) and (x1, y1, x3, y3), then x and y by lanes.
            let lo = |a: *const f64| _mm256_castpd128_pd256(_mm_loadu_pd(a));
            let a = _mm256_insertf128_pd::<1>(lo(p0), _mm_loadu_pd(p2));
            let b = _mm256_insertf128_pd::<1>(lo(p1), _mm_loadu_pd(p3));
            let (cx, cy) = (_mm256_unpacklo_pd(a, b), _mm256_unpackhi_pd(a, b));
            let cz = _mm256_set_pd(*p3.add(2), *p2.add(2), *p1.add(2), *p0.add(2));
            let dx = _mm256_sub_pd(vx, cx);
            let dy = _mm256_sub_pd(vy, cy);
            let dz = _mm256_sub_pd(vz, cz);
            let s = _mm256_add_pd(
                _mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy)),
                _mm256_mul_pd(dz, dz),
            );
            _mm256_storeu_pd(r2.as_mut_ptr().add(k), s);
        }
    }
}
