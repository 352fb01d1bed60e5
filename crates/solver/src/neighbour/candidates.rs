//! The inner loop of the neighbour search. Consecutive particles mostly share a cell
//! (Z-order), so the points of the 27 cells around that cell are gathered once per run into
//! contiguous coordinate arrays, keeping only those within the support of the box around
//! the run's particles (four at a time with AVX2, `gather_avx2`). Each particle of the run
//! then scans them branch-free (four at a time with AVX2, `hits_avx2`): every candidate is
//! written to the hit arrays and the hit count advances only when it lies within the
//! support. Kernel values are evaluated for the hits alone, in one vectorised loop.
//!
//! Each thread keeps three candidate sets per run: every point (for fluid particles), the
//! fluid points only (a rigid particle's list and moving share), and the rigid points only
//! (a rigid particle's static share, recomputed only where the rigid set changed).

use super::ChunkLists;
use super::grid::CellGrid;
use crate::Vec3;
use crate::domain::Domain;
use crate::kernel::Kernel;
use std::cell::RefCell;

/// Per-thread buffers, reused between runs and steps (no allocation once grown). The
/// arrays only grow; `len` candidates are valid.
#[derive(Default)]
pub(super) struct Candidates {
    len: usize,
    x: Vec<f64>,
    y: Vec<f64>,
    z: Vec<f64>,
    id: Vec<u32>,
    wt: Vec<f64>,
    hit: Vec<u32>,
    hit_r2: Vec<f64>,
    /// Squared distance of every candidate to the particle scanned.
    cand_r2: Vec<f64>,
    /// The hits' neighbour indices, (dW/dr)/r and W, compacted (self excluded), copied to
    /// the lists in bulk.
    out_j: Vec<u32>,
    out_gf: Vec<f64>,
    out_w: Vec<f64>,
    /// The hits of a static sum: (partner id, candidate slot), sorted by id.
    by_id: Vec<(u32, u32)>,
}

/// The three sets of one run (see the module's text).
#[derive(Default)]
pub(super) struct RunCandidates {
    pub all: Candidates,
    pub fluid: Candidates,
    pub rigid: Candidates,
}

thread_local! {
    pub(super) static CANDIDATES: RefCell<RunCandidates> = RefCell::new(RunCandidates::default());
}

impl Candidates {
    /// Drops every candidate.
    pub(super) fn clear(&mut self) {
        self.len = 0;
    }

    fn reserve(&mut self, n: usize) {
        if self.x.len() < n {
            for v in [
                &mut self.x,
                &mut self.y,
                &mut self.z,
                &mut self.wt,
                &mut self.cand_r2,
            ] {
                v.resize(n, 0.0);
            }
            self.id.resize(n, 0);
            self.hit.resize(n, 0);
            self.hit_r2.resize(n, 0.0);
            self.out_j.resize(n, 0);
            self.out_gf.resize(n, 0.0);
            self.out_w.resize(n, 0.0);
        }
    }

    /// Gathers the points of the cells `row` of `grid` (u32::MAX: none), with weights `wt`,
    /// that lie within squared distance `h2` of the box `lo`..`hi` around the run's particles
    /// (`None`: keep all, for periodic domains) and whose index passes `keep`, in grid order.
    pub(super) fn gather(
        &mut self,
        grid: &CellGrid,
        row: &[u32; 27],
        wt: &[f64],
        run_box: Option<(Vec3, Vec3)>,
        h2: f64,
        keep: impl Fn(u32) -> bool,
    ) {
        // The row's cells as spans of sorted positions, a cell that follows the last one
        // in sorted order merged into its span (the same points in the same order, in
        // fewer and longer runs: cells hold two points on average in a thin splat).
        let mut spans = [(0u32, 0u32); 27];
        let (mut ns, mut total) = (0usize, 0usize);
        for &c in row.iter().filter(|&&c| c != u32::MAX) {
            let (a, b) = grid.cell_span(c);
            total += (b - a) as usize;
            if ns > 0 && spans[ns - 1].1 == a {
                spans[ns - 1].1 = b;
            } else {
                spans[ns] = (a, b);
                ns += 1;
            }
        }
        let spans = &spans[..ns];
        self.reserve(total + 3);
        if total == 0 {
            self.len = 0;
            return;
        }
        let (lo, hi, cull) = match run_box {
            Some((lo, hi)) => (lo, hi, h2),
            None => (Vec3::zeros(), Vec3::zeros(), f64::INFINITY),
        };
        let mut m = 0usize;
        // Four points at a time where AVX2 is compiled in (3 slots of slack past the points).
        #[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
        {
            let mut out = super::gather_avx2::Out {
                x: &mut self.x[..total + 3],
                y: &mut self.y[..total + 3],
                z: &mut self.z[..total + 3],
                id: &mut self.id[..total + 3],
                wt: &mut self.wt[..total + 3],
            };
            let mut written = 0usize;
            for &(a, b) in spans {
                let (xs, start, ids) = grid.span_points(a, b);
                let bounds = (&lo, &hi, cull);
                m = super::gather_avx2::span(
                    xs, start, ids, wt, bounds, &keep, &mut out, m, written,
                );
                written += xs.len();
            }
        }
        // One at a time elsewhere: the outputs sliced to one length, so that one bound
        // covers them all. Every point is written, and kept (m advances) only within the
        // support of the box; m <= written < total.
        #[cfg(not(all(target_arch = "x86_64", target_feature = "avx2")))]
        {
            let (cx, cy, cz) = (
                &mut self.x[..total],
                &mut self.y[..total],
                &mut self.z[..total],
            );
            let (cid, cwt) = (&mut self.id[..total], &mut self.wt[..total]);
            // (A macro: as a closure called from two loops it is not inlined, 6 % of the
            // search.)
            macro_rules! put {
                ($p:expr, $j:expr) => {{
                    let (p, j): (&Vec3, u32) = ($p, $j);
                    let d = (lo - p).sup(&(p - hi)).sup(&Vec3::zeros());
                    let c = m.min(total - 1);
                    cx[c] = p.x;
                    cy[c] = p.y;
                    cz[c] = p.z;
                    cid[c] = j;
                    cwt[c] = wt[j as usize];
                    // `&`, not `&&`: a branch on the cull mispredicts about half the time.
                    m += ((d.norm_squared() < cull) & keep(j)) as usize;
                }};
            }
            for &(a, b) in spans {
                // Points stored in index order (the static grid) or through their ids.
                let (xs, start, ids) = grid.span_points(a, b);
                if ids.is_empty() {
                    for (k, p) in xs.iter().enumerate() {
                        put!(p, start + k as u32);
                    }
                } else {
                    for (p, &(_, j)) in xs.iter().zip(ids) {
                        put!(p, j);
                    }
                }
            }
        }
        self.len = m;
    }

    /// Appends the neighbours of `xi` (squared support `h2`, `skip` excluded: u32::MAX for
    /// none) to `out` and returns (sum wt_j W_ij,
    /// sum wt_j r_ij^2 (dW/dr)/r) over them.
    /// Periodic domains take the minimum image of every candidate.
    #[inline]
    #[allow(clippy::too_many_arguments)]
    pub(super) fn scan(
        &mut self,
        xi: &Vec3,
        skip: u32,
        h2: f64,
        periodic: Option<&Domain>,
        kernel: &Kernel,
        out: &mut ChunkLists,
    ) -> (f64, f64) {
        let cnt = self.hits(xi, h2, periodic);
        if cnt == 0 {
            return (0.0, 0.0);
        }
        let hit = &self.hit[..cnt];
        let hit_r2 = &self.hit_r2[..cnt];
        let (oj, ogf, ow) = (
            &mut self.out_j[..cnt],
            &mut self.out_gf[..cnt],
            &mut self.out_w[..cnt],
        );
        // Kernel values of every hit in one vectorised loop; then the partners and sums,
        // with self (at most one hit) found rather than compacted out, and left out of the
        // copy (its weight is zeroed: adding +0.0 or -0.0 leaves the sums bitwise as they
        // were).
        kernel.pairs_of_squares(hit_r2, ow, ogf);
        let (mut s, mut t) = (0.0, 0.0);
        let mut me = cnt;
        for (h, ((&k, &r2), oj)) in hit.iter().zip(hit_r2).zip(oj.iter_mut()).enumerate() {
            let k = k as usize;
            let j = self.id[k];
            *oj = j;
            let keep = j != skip;
            me = if keep { me } else { h };
            let wt = if keep { self.wt[k] } else { 0.0 };
            s += wt * ow[h];
            t += wt * r2 * ogf[h];
        }
        let after = (me + 1).min(cnt);
        out.index.extend_from_slice(&oj[..me]);
        out.index.extend_from_slice(&oj[after..]);
        out.grad_factor.extend_from_slice(&ogf[..me]);
        out.grad_factor.extend_from_slice(&ogf[after..]);
        (s, t)
    }

    /// Writes the slots and squared distances of the candidates within the support of `xi`
    /// to `hit` and `hit_r2`, and returns how many there are.
    #[inline]
    fn hits(&mut self, xi: &Vec3, h2: f64, periodic: Option<&Domain>) -> usize {
        let n = self.len;
        if n == 0 {
            return 0;
        }
        let (hit, hit_r2) = (&mut self.hit[..n], &mut self.hit_r2[..n]);
        let mut cnt = 0usize;
        match periodic {
            #[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
            None => {
                let (x, y, z) = (&self.x[..n], &self.y[..n], &self.z[..n]);
                cnt = super::hits_avx2::hits(x, y, z, xi, h2, hit, hit_r2);
            }
            #[cfg(not(all(target_arch = "x86_64", target_feature = "avx2")))]
            None => {
                let (x, y, z) = (&self.x[..n], &self.y[..n], &self.z[..n]);
                cnt = scalar_hits(x, y, z, xi, h2, &mut self.cand_r2, hit, hit_r2);
            }
            Some(d) => {
                let xyz = self.x[..n].iter().zip(&self.y[..n]).zip(&self.z[..n]);
                for (k, ((&cx, &cy), &cz)) in xyz.enumerate() {
                    let r2 = d.delta(xi, &Vec3::new(cx, cy, cz)).norm_squared();
                    let c = cnt.min(n - 1);
                    hit[c] = k as u32;
                    hit_r2[c] = r2;
                    cnt += (r2 < h2) as usize;
                }
            }
        }
        cnt
    }

    /// (sum wt_j W_ij, sum wt_j r_ij^2 (dW/dr)/r) over the candidates within the support of
    /// `xi` but `skip`, summed in the order of their ids `pid` (so the sum depends on the
    /// set of partners alone, not on the particles' order: a value cached across steps and
    /// one recomputed after a restore agree bitwise).
    pub(super) fn sums_by_id(
        &mut self,
        xi: &Vec3,
        skip: u32,
        h2: f64,
        periodic: Option<&Domain>,
        kernel: &Kernel,
        pid: &[u32],
    ) -> (f64, f64) {
        let cnt = self.hits(xi, h2, periodic);
        self.by_id.clear();
        for (h, &k) in self.hit[..cnt].iter().enumerate() {
            let j = self.id[k as usize];
            if j != skip {
                self.by_id.push((pid[j as usize], h as u32));
            }
        }
        self.by_id.sort_unstable();
        let (mut s, mut t) = (0.0, 0.0);
        for &(_, h) in &self.by_id {
            let (k, r2) = (self.hit[h as usize] as usize, self.hit_r2[h as usize]);
            let (w, gf) = kernel.pair(r2.sqrt());
            s += self.wt[k] * w;
            t += self.wt[k] * r2 * gf;
        }
        (s, t)
    }
}

/// The portable loop of [`Candidates::hits`] (non-periodic; `r2s` scratch at least as long
/// as `xs`): every candidate's r^2 in one vectorised loop, then compacted (two store streams
/// only, so the loop keeps its pointers in registers; cnt <= k < n keeps the writes in
/// bounds). Bitwise the AVX2 loop's result.
#[cfg_attr(all(target_arch = "x86_64", target_feature = "avx2"), allow(dead_code))]
#[allow(clippy::too_many_arguments)]
pub(super) fn scalar_hits(
    xs: &[f64],
    ys: &[f64],
    zs: &[f64],
    xi: &Vec3,
    h2: f64,
    r2s: &mut [f64],
    hit: &mut [u32],
    hit_r2: &mut [f64],
) -> usize {
    let n = xs.len();
    let (r2s, hit, hit_r2) = (&mut r2s[..n], &mut hit[..n], &mut hit_r2[..n]);
    for (((r2, &cx), &cy), &cz) in r2s.iter_mut().zip(xs).zip(ys).zip(zs) {
        let (dx, dy, dz) = (xi.x - cx, xi.y - cy, xi.z - cz);
        *r2 = dx * dx + dy * dy + dz * dz;
    }
    let mut cnt = 0usize;
    for (k, &r2) in r2s.iter().enumerate() {
        let c = cnt.min(n - 1);
        hit[c] = k as u32;
        hit_r2[c] = r2;
        cnt += (r2 < h2) as usize;
    }
    cnt
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// The straightforward loop: every candidate in slot order, kept where r^2 < h^2.
    fn oracle(x: &[f64], y: &[f64], z: &[f64], xi: &Vec3, h2: f64) -> Vec<(u32, u64)> {
        (0..x.len())
            .filter_map(|k| {
                let (dx, dy, dz) = (xi.x - x[k], xi.y - y[k], xi.z - z[k]);
                let r2 = dx * dx + dy * dy + dz * dz;
                (r2 < h2).then_some((k as u32, r2.to_bits()))
            })
            .collect()
    }

    /// The gather's candidates, (x, y, z, index, weight) bits in slot order.
    fn gathered(c: &Candidates) -> Vec<(u64, u64, u64, u32, u64)> {
        (0..c.len)
            .map(|k| {
                (
                    c.x[k].to_bits(),
                    c.y[k].to_bits(),
                    c.z[k].to_bits(),
                    c.id[k],
                    c.wt[k].to_bits(),
                )
            })
            .collect()
    }

    proptest! {
        /// The gather (AVX2 where compiled in) keeps, in grid order, exactly the points of
        /// the row's cells within the cull of the run's box that pass `keep`, on a grid with
        /// its (key, index) entries and on a released one, for every cell size mod 4.
        #[test]
        fn gather_keeps_the_oracles_points(
            n in 0usize..400,
            seed in 0u64..1000,
            centre in 0usize..160,
            every in 1u32..4,
            released in any::<bool>(),
        ) {
            use crate::rng::SplitMix64;
            use super::super::{CellGrid, GridSpec};
            let h = 0.25;
            let domain = Domain {
                min: Vec3::new(-10.0, -10.0, -10.0),
                max: Vec3::new(10.0, 10.0, 10.0),
                periodic: [false; 3],
            };
            let spec = GridSpec::new(&domain, h).unwrap();
            let mut rng = SplitMix64(seed);
            let mut x: Vec<Vec3> = (0..n).map(|_| Vec3::new(rng.unit(), rng.unit(), rng.unit())).collect();
            let mut grid = CellGrid::default();
            grid.build(&spec, &x);
            if released {
                // Stored in sorted order, as the walls are: point index = sorted position.
                x = grid.z_order().map(|i| x[i as usize]).collect();
                grid.build(&spec, &x);
                grid.release_index();
            }
            let wt: Vec<f64> = (0..n).map(|j| 1.0 + j as f64).collect();
            let xi = x.get(centre).copied().unwrap_or(Vec3::new(0.5, 0.5, 0.5));
            let row = grid.neighbour_row(&spec, spec.cell(&xi));
            let (lo, hi) = (xi - Vec3::new(0.05, 0.1, 0.0), xi + Vec3::new(0.1, 0.0, 0.07));
            let keep = |j: u32| j.is_multiple_of(every);
            let mut want = Vec::new();
            for &c in row.iter().filter(|&&c| c != u32::MAX) {
                let (xs, start, ids) = grid.cell_points(c);
                for (k, p) in xs.iter().enumerate() {
                    let j = if ids.is_empty() { start + k as u32 } else { ids[k].1 };
                    let d = (lo - p).sup(&(p - hi)).sup(&Vec3::zeros());
                    if d.norm_squared() < h * h && keep(j) {
                        want.push((p.x.to_bits(), p.y.to_bits(), p.z.to_bits(), j, wt[j as usize].to_bits()));
                    }
                }
            }
            let mut c = Candidates::default();
            c.gather(&grid, &row, &wt, Some((lo, hi)), h * h, keep);
            prop_assert_eq!(gathered(&c), want);
        }

        /// Both hit loops (AVX2 where compiled in, and the portable one) give the oracle's
        /// hits, in order, with bitwise its squared distances, for every count mod 4 and
        /// candidates on the support (r^2 = h^2 exactly is not a hit).
        #[test]
        fn hit_loops_are_bitwise_the_oracle(
            pts in prop::collection::vec((-2i32..=2, -2i32..=2, -2i32..=2, 0.0f64..1.0), 0..40),
        ) {
            let xi = Vec3::new(0.25, -0.5, 0.125);
            let h2 = 1.0;
            // Lattice points at distance exactly 1 along an axis, and scattered ones.
            let p: Vec<Vec3> = pts
                .iter()
                .map(|&(a, b, c, f)| {
                    let l = Vec3::new(a as f64, b as f64, c as f64) * 0.5;
                    if f < 0.3 { xi + Vec3::new(1.0, 0.0, 0.0) } else { xi + l * f }
                })
                .collect();
            let (x, y, z): (Vec<f64>, Vec<f64>, Vec<f64>) =
                (p.iter().map(|v| v.x).collect(), p.iter().map(|v| v.y).collect(), p.iter().map(|v| v.z).collect());
            let want = oracle(&x, &y, &z, &xi, h2);
            let n = x.len();
            let (mut hit, mut hit_r2, mut r2s) = (vec![0u32; n], vec![0.0; n], vec![0.0; n]);
            let cnt = scalar_hits(&x, &y, &z, &xi, h2, &mut r2s, &mut hit, &mut hit_r2);
            let got: Vec<(u32, u64)> = (0..cnt).map(|h| (hit[h], hit_r2[h].to_bits())).collect();
            prop_assert_eq!(&got, &want);
            #[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
            {
                let (mut hit, mut hit_r2) = (vec![0u32; n], vec![0.0; n]);
                let cnt = super::super::hits_avx2::hits(&x, &y, &z, &xi, h2, &mut hit, &mut hit_r2);
                let got: Vec<(u32, u64)> = (0..cnt).map(|h| (hit[h], hit_r2[h].to_bits())).collect();
                prop_assert_eq!(&got, &want);
            }
        }
    }
}
