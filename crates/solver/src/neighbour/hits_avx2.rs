//! The search's innermost loop with AVX2: four candidates at a time, the squared distance
//! computed as the scalar loop does (bitwise: the same operations in the same order, no
//! FMA), compared with h^2, and the hits packed to the front by a permutation from a
//! 16-entry table (AVX2 has no compress instruction). The scalar loop runs where AVX2 is not
//! compiled in, and for the last candidates.

use crate::Vec3;
use std::arch::x86_64::*;

/// For each 4-bit hit mask: the 32-bit lanes that move the hits' doubles to the front.
pub(super) const PERM_F64: [[i32; 8]; 16] = lanes::<8>();
/// For each 4-bit hit mask: the lanes that move the hits' u32 slots to the front.
pub(super) const PERM_U32: [[i32; 4]; 16] = lanes::<4>();

/// The permutation tables: W = 8 for doubles (two 32-bit lanes each), 4 for u32.
const fn lanes<const W: usize>() -> [[i32; W]; 16] {
    let mut t = [[0i32; W]; 16];
    let mut m = 0;
    while m < 16 {
        let mut n = 0;
        let mut l: usize = 0;
        while l < 4 {
            if m & (1 << l) != 0 {
                if W == 8 {
                    t[m][2 * n] = 2 * l as i32;
                    t[m][2 * n + 1] = 2 * l as i32 + 1;
                } else {
                    t[m][n] = l as i32;
                }
                n += 1;
            }
            l += 1;
        }
        m += 1;
    }
    t
}

/// Writes the slots and squared distances of the candidates `(x, y, z)\[k\]` within squared
/// distance `h2` of `xi` to the front of `hit` and `hit_r2` (each at least as long as `x`),
/// in slot order, and returns how many there are: bitwise the scalar loop's result.
pub(super) fn hits(
    xs: &[f64],
    ys: &[f64],
    zs: &[f64],
    xi: &Vec3,
    h2: f64,
    hit: &mut [u32],
    hit_r2: &mut [f64],
) -> usize {
    let n = xs.len();
    assert!(ys.len() == n && zs.len() == n && hit.len() >= n && hit_r2.len() >= n);
    let mut cnt = 0usize;
    let mut k = 0usize;
    // SAFETY: the loads read xs, ys, zs[k..k + 4] with k + 4 <= n; the stores write
    // hit[cnt..cnt + 4] and hit_r2[cnt..cnt + 4] with cnt <= k, so within n <= their
    // lengths; the table rows are read whole. AVX2 is compiled in (this module's cfg).
    unsafe {
        let (vx, vy, vz) = (
            _mm256_set1_pd(xi.x),
            _mm256_set1_pd(xi.y),
            _mm256_set1_pd(xi.z),
        );
        let vh2 = _mm256_set1_pd(h2);
        let mut slots = _mm_setr_epi32(0, 1, 2, 3);
        let four = _mm_set1_epi32(4);
        while k + 4 <= n {
            let dx = _mm256_sub_pd(vx, _mm256_loadu_pd(xs.as_ptr().add(k)));
            let dy = _mm256_sub_pd(vy, _mm256_loadu_pd(ys.as_ptr().add(k)));
            let dz = _mm256_sub_pd(vz, _mm256_loadu_pd(zs.as_ptr().add(k)));
            let r2 = _mm256_add_pd(
                _mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy)),
                _mm256_mul_pd(dz, dz),
            );
            let mask = _mm256_movemask_pd(_mm256_cmp_pd::<_CMP_LT_OQ>(r2, vh2)) as usize;
            let p = _mm256_loadu_si256(PERM_F64[mask].as_ptr().cast());
            let packed = _mm256_permutevar8x32_ps(_mm256_castpd_ps(r2), p);
            _mm256_storeu_ps(hit_r2.as_mut_ptr().add(cnt).cast(), packed);
            let q = _mm_loadu_si128(PERM_U32[mask].as_ptr().cast());
            let ks = _mm_permutevar_ps(_mm_castsi128_ps(slots), q);
            _mm_storeu_ps(hit.as_mut_ptr().add(cnt).cast(), ks);
            cnt += mask.count_ones() as usize;
            slots = _mm_add_epi32(slots, four);
            k += 4;
        }
    }
    for k in k..n {
        let (dx, dy, dz) = (xi.x - xs[k], xi.y - ys[k], xi.z - zs[k]);
        let r2 = dx * dx + dy * dy + dz * dz;
        hit[cnt] = k as u32;
        hit_r2[cnt] = r2;
        cnt += (r2 < h2) as usize;
    }
    cnt
}
