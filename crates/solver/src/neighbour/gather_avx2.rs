//! The gather's loop with AVX2: four points of a span of cells at a time, moved from the
//! packed (x, y, z) triples into three coordinate vectors, culled by their distance to the
//! run's box, and the kept ones packed to the front of the candidate arrays by the
//! permutations of `hits_avx2` (every lane is written; the count advances by the kept
//! ones). The last points of a span go through a padded block with the spare lanes masked
//! out. The candidates and their order are the scalar loop's.

use super::hits_avx2::{PERM_F64, PERM_U32};
use crate::Vec3;
use std::arch::x86_64::*;

/// The candidate arrays of one gather (each as long as the gather's total).
pub(super) struct Out<'a> {
    pub x: &'a mut [f64],
    pub y: &'a mut [f64],
    pub z: &'a mut [f64],
    pub id: &'a mut [u32],
    pub wt: &'a mut [f64],
}

/// Gathers the points `xs` of one span of cells (point index `start + k`, or `ids[k].1`
/// where `ids` is not empty; weights `wt`) whose squared distance to the box `lo`..`hi` is
/// below `cull` and whose index passes `keep`, to `out` from slot `m`, with `written`
/// points written before (so `m <= written`); `out`'s arrays hold 3 slots of slack past
/// the gather's points (`written + xs.len() + 3 <= len`). Returns the new `m`.
#[allow(clippy::too_many_arguments)]
#[inline]
pub(super) fn span(
    xs: &[Vec3],
    start: u32,
    ids: &[(u64, u32)],
    wt: &[f64],
    (lo, hi, cull): (&Vec3, &Vec3, f64),
    keep: &impl Fn(u32) -> bool,
    out: &mut Out,
    mut m: usize,
    written: usize,
) -> usize {
    let len = xs.len();
    let cap = out.x.len();
    assert!(
        m <= written
            && written + len + 3 <= cap
            && out.y.len() == cap
            && out.z.len() == cap
            && out.id.len() == cap
            && out.wt.len() == cap
            && (ids.is_empty() || ids.len() == len)
    );
    let index = |k: usize| {
        if ids.is_empty() {
            start + k as u32
        } else {
            ids[k].1
        }
    };
    // SAFETY: Vec3 is three contiguous f64 (nalgebra's column storage), so a block's loads
    // read the 12 doubles of four points (of `xs`, or of the padded copy `pad`); the stores
    // write slots m..m + 4 with m <= written + k and k < len, so within
    // written + len + 3 <= cap, every array's length; the table rows are read whole. AVX2 is
    // compiled in (this module's cfg).
    unsafe {
        let (lx, ly, lz) = (
            _mm256_set1_pd(lo.x),
            _mm256_set1_pd(lo.y),
            _mm256_set1_pd(lo.z),
        );
        let (hx, hy, hz) = (
            _mm256_set1_pd(hi.x),
            _mm256_set1_pd(hi.y),
            _mm256_set1_pd(hi.z),
        );
        let (zero, vcull) = (_mm256_setzero_pd(), _mm256_set1_pd(cull));
        // (lo - c).max(c - hi).max(0), one coordinate of the box distance.
        let out_by = |c: __m256d, l: __m256d, h: __m256d| {
            _mm256_max_pd(
                _mm256_max_pd(_mm256_sub_pd(l, c), _mm256_sub_pd(c, h)),
                zero,
            )
        };
        // Four points from q (indices j, the lanes below `lanes` real) to slot m.
        let mut block = |q: *const f64, j: [u32; 4], lanes: usize, m: &mut usize| {
            // [x0 y0 | x2 y2], [z0 x1 | z2 x3], [y1 z1 | y3 z3].
            let m0 = _mm256_loadu2_m128d(q.add(6), q);
            let m1 = _mm256_loadu2_m128d(q.add(8), q.add(2));
            let m2 = _mm256_loadu2_m128d(q.add(10), q.add(4));
            let vx = _mm256_shuffle_pd::<0b1010>(m0, m1);
            let vy = _mm256_shuffle_pd::<0b0101>(m0, m2);
            let vz = _mm256_shuffle_pd::<0b1010>(m1, m2);
            let (dx, dy, dz) = (out_by(vx, lx, hx), out_by(vy, ly, hy), out_by(vz, lz, hz));
            let d2 = _mm256_add_pd(
                _mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy)),
                _mm256_mul_pd(dz, dz),
            );
            let kept = (keep(j[0]) as usize)
                | (keep(j[1]) as usize) << 1
                | (keep(j[2]) as usize) << 2
                | (keep(j[3]) as usize) << 3;
            let near = _mm256_movemask_pd(_mm256_cmp_pd::<_CMP_LT_OQ>(d2, vcull)) as usize;
            let mask = near & kept & ((1 << lanes) - 1);
            let w = _mm256_setr_pd(
                wt[j[0] as usize],
                wt[j[1] as usize],
                wt[j[2] as usize],
                wt[j[3] as usize],
            );
            let pf = _mm256_loadu_si256(PERM_F64[mask].as_ptr().cast());
            let pack = |v: __m256d| _mm256_permutevar8x32_ps(_mm256_castpd_ps(v), pf);
            _mm256_storeu_ps(out.x.as_mut_ptr().add(*m).cast(), pack(vx));
            _mm256_storeu_ps(out.y.as_mut_ptr().add(*m).cast(), pack(vy));
            _mm256_storeu_ps(out.z.as_mut_ptr().add(*m).cast(), pack(vz));
            _mm256_storeu_ps(out.wt.as_mut_ptr().add(*m).cast(), pack(w));
            let pu = _mm_loadu_si128(PERM_U32[mask].as_ptr().cast());
            let vj = _mm_loadu_si128(j.as_ptr().cast());
            let packed = _mm_permutevar_ps(_mm_castsi128_ps(vj), pu);
            _mm_storeu_ps(out.id.as_mut_ptr().add(*m).cast(), packed);
            *m += mask.count_ones() as usize;
        };
        let full = len & !3;
        let p = xs.as_ptr().cast::<f64>();
        for k in (0..full).step_by(4) {
            let j = [index(k), index(k + 1), index(k + 2), index(k + 3)];
            block(p.add(3 * k), j, 4, &mut m);
        }
        let rest = len - full;
        if rest > 0 {
            // The last points, padded with copies of the first of them (valid indices).
            let mut pad = [xs[full]; 4];
            pad[..rest].copy_from_slice(&xs[full..]);
            let mut j = [index(full); 4];
            for (l, jl) in j.iter_mut().enumerate().take(rest) {
                *jl = index(full + l);
            }
            block(pad.as_ptr().cast::<f64>(), j, rest, &mut m);
        }
    }
    m
}
