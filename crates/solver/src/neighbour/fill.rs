//! One chunk of the neighbour search: the lists, kernel sums and lattice moments of
//! particles `c * CHUNK..` against one grid. Consecutive particles mostly share a cell
//! (Z-order), so each run of one cell gathers its neighbour cells' points once, in up to
//! three sets: every point (for fluid particles), the fluid points (for rigid ones, which
//! list only fluid partners) and the rigid points (where a rigid particle's cached share
//! must be recomputed).

use super::ChunkLists;
use super::candidates::{CANDIDATES, Candidates};
use super::cell_flags::{DIRTY, FLUID, NEAR_DIRTY, NEAR_FLUID};
use super::grid::{CellGrid, GridSpec, near_key_edge};
use crate::Vec3;
use crate::domain::Domain;
use crate::kernel::Kernel;
use crate::par::CHUNK;
use crate::state::Phase;

/// What every chunk of one fill reads.
pub(super) struct Fill<'a> {
    pub spec: &'a GridSpec,
    pub domain: &'a Domain,
    pub kernel: &'a Kernel,
    pub x: &'a [Vec3],
    pub phase: &'a [Phase],
    /// Stable ids (the order rigid shares are summed in).
    pub pid: &'a [u32],
    /// The grid of the listed particles, and the grid searched with its weights.
    pub grid: &'a CellGrid,
    pub other: &'a CellGrid,
    pub wt: &'a [f64],
    /// Per cell of `grid`, where any particle is rigid: the `cell_flags` bits (empty
    /// otherwise); whether any cell is DIRTY.
    pub flags: &'a [u8],
    pub any_dirty: bool,
    /// The dynamic lists (against `grid` itself: self skipped, rigid particles listed);
    /// else the boundary lists.
    pub dynamic: bool,
    pub h2: f64,
}

/// One chunk's outputs (all indexed from the chunk's first particle).
pub(super) struct ChunkOut<'a> {
    pub lists: &'a mut ChunkLists,
    pub sum: &'a mut [f64],
    pub trace: &'a mut [f64],
    pub share_w: &'a mut [f64],
    pub share_t: &'a mut [f64],
}

impl Fill<'_> {
    /// Rigid particles list their fluid neighbours (heat, and the pairs' symmetry) but
    /// never other rigid or boundary particles: static among themselves.
    fn listed(&self, i: usize) -> bool {
        match self.phase[i] {
            Phase::Fluid => true,
            Phase::Rigid => self.dynamic,
            Phase::Escaped => false,
        }
    }

    /// Bounding box of the listed particles that will reuse the gather made for particle
    /// i: those up to the next listed particle of another cell (unlisted particles are
    /// skipped and do not end the run).
    fn run_box(&self, i: usize, end: usize, cell: u32) -> (Vec3, Vec3) {
        let x = self.x;
        let (mut lo, mut hi) = (x[i], x[i]);
        for (j, xj) in x.iter().enumerate().take(end).skip(i + 1) {
            if !self.listed(j) {
                continue;
            }
            if self.grid.cell_of(j) != cell {
                break;
            }
            lo = lo.inf(xj);
            hi = hi.sup(xj);
        }
        (lo, hi)
    }

    /// Fills chunk `c`. `RIGID`: whether any particle is rigid (all-fluid scenes run the
    /// plain loop).
    pub(super) fn chunk<const RIGID: bool>(&self, c: usize, o: ChunkOut) {
        let (x, phase, other, h2) = (self.x, self.phase, self.other, self.h2);
        let out = o.lists;
        // Reserve last step's size plus 3 % so that the lists do not double (the lists are
        // most of a fluid particle's memory: 10 % cost 40 B a particle); release what
        // is more than twice that (a chunk of the Z-order whose fluid froze lists a rigid
        // particle's fluid partners alone, a tenth of its fluid lists).
        let (len, cap) = (out.index.len(), out.index.capacity());
        out.clear();
        let want = len + len / 32;
        if cap < want {
            out.reserve_exact(want);
        } else if cap > 2 * want + crate::buffer::SHRINK_FLOOR {
            out.shrink_to(want);
        }
        let skip = |i: usize| if self.dynamic { i as u32 } else { u32::MAX };
        let pd = self.domain.any_periodic().then_some(self.domain);
        let end = ((c + 1) * CHUNK).min(x.len());
        CANDIDATES.with_borrow_mut(|sets| {
            let mut cell = u32::MAX;
            // The last row looked up, and the cell coordinates it is around.
            let mut last_row: Option<([i64; 3], [u32; 27])> = None;
            // This run's row, box, whether the other grid is near, which of the three
            // candidate sets are gathered, and whether a rigid particle froze within reach.
            let (mut row, mut bbox, mut near) = ([u32::MAX; 27], None, false);
            let (mut gathered, mut dirty_run) = ([false; 3], false);
            for i in c * CHUNK..end {
                if self.listed(i) {
                    // Grow by a sixteenth rather than doubling when the lists outgrow their
                    // reserve (compression at impact).
                    if out.index.capacity() - out.index.len() < 512 {
                        let extra = (out.index.capacity() / 16).max(1024);
                        out.reserve_exact(extra);
                    }
                    if self.grid.cell_of(i) != cell {
                        cell = self.grid.cell_of(i);
                        gathered = [false; 3];
                        let coord = self.grid.cell_coord(cell);
                        near = other.may_neighbour(coord);
                        // A cell of rigid particles with no fluid and no dirty cell near it
                        // has nothing to gather (see `cell_flags`).
                        if RIGID
                            && self.dynamic
                            && self.flags[cell as usize] & (NEAR_FLUID | NEAR_DIRTY) == 0
                            && !near_key_edge(coord)
                        {
                            (near, dirty_run) = (false, false);
                        }
                        if near {
                            row = match &last_row {
                                Some((pc, prow)) => {
                                    other.neighbour_row_after(self.spec, coord, *pc, prow)
                                }
                                None => other.neighbour_row(self.spec, coord),
                            };
                            last_row = Some((coord, row));
                            bbox = pd.is_none().then(|| self.run_box(i, end, cell));
                            dirty_run = RIGID
                                && self.dynamic
                                && self.any_dirty
                                && row
                                    .iter()
                                    .any(|&r| r != u32::MAX && self.flags[r as usize] & DIRTY != 0);
                        }
                    }
                    // Fluid particles scan every point; rigid ones (dynamic lists only) the
                    // fluid points, plus the rigid points where their share is recomputed.
                    let rigid = RIGID && phase[i] == Phase::Rigid;
                    let mut take = |set: usize, cand: &mut Candidates| {
                        if !std::mem::replace(&mut gathered[set], true) {
                            let wt = self.wt;
                            if !near {
                                cand.clear();
                            } else if set == 0 {
                                cand.gather(other, &row, wt, bbox, h2, |_| true);
                            } else {
                                let want = [Phase::Fluid, Phase::Fluid, Phase::Rigid][set];
                                let keep = |j: u32| phase[j as usize] == want;
                                // The fluid points: only from cells that hold fluid.
                                let mut fluid_row = row;
                                if set == 1 {
                                    for r in &mut fluid_row {
                                        if *r != u32::MAX && self.flags[*r as usize] & FLUID == 0 {
                                            *r = u32::MAX;
                                        }
                                    }
                                }
                                cand.gather(other, &fluid_row, wt, bbox, h2, keep);
                            }
                        }
                    };
                    let set = if rigid {
                        &mut sets.fluid
                    } else {
                        &mut sets.all
                    };
                    take(rigid as usize, set);
                    let (s, t) = set.scan(&x[i], skip(i), h2, pd, self.kernel, out);
                    let l = i - c * CHUNK;
                    o.sum[l] += s;
                    o.trace[l] += t;
                    if rigid {
                        if dirty_run || o.share_w[l].is_nan() {
                            take(2, &mut sets.rigid);
                            (o.share_w[l], o.share_t[l]) = sets.rigid.sums_by_id(
                                &x[i],
                                i as u32,
                                h2,
                                pd,
                                self.kernel,
                                self.pid,
                            );
                        }
                        o.sum[l] += o.share_w[l];
                        o.trace[l] += o.share_t[l];
                    }
                }
                out.finish_particle();
            }
        });
    }
}
