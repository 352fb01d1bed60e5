//! Uniform cell grid over a sparse set of occupied cells.
//!
//! Points are binned into cells of edge >= the support radius, sorted by the Z-order key of
//! their cell (unique (key, index) pairs, so the order is deterministic), and occupied cells
//! are found through an open-addressing hash table. Memory grows with the number of
//! occupied cells, not with the domain volume, so splashes far from the splat cost nothing.
//! Where the box of occupied cells holds at most a few cells per point, a dense index over
//! it answers the row lookups instead (the same rows, with loads instead of hash probes).

use super::zorder::morton;
use crate::Vec3;
use crate::domain::Domain;
use rayon::prelude::*;

/// Offset that maps signed cell coordinates into the 21-bit Morton range.
const OFFSET: i64 = 1 << 20;
const MAX_COORD: i64 = (1 << 21) - 1;
const EMPTY: u64 = u64::MAX;
/// Key of the cell that holds parked points: after every real key (Morton keys of 21-bit
/// coordinates use 63 bits) and absent from the table, so that no search finds them.
const PARKED: u64 = u64::MAX - 1;

/// How positions map to cells; shared by every grid of one simulation.
#[derive(Clone, Copy, Debug)]
pub struct GridSpec {
    origin: Vec3,
    inv_cell: Vec3,
    /// Number of cells along a periodic axis (None: not periodic).
    wrap: [Option<i64>; 3],
}

impl GridSpec {
    /// Cells of edge >= `h` over `domain`. Along a periodic axis the edge is stretched so that
    /// a whole number (at least 3) of cells spans the domain.
    pub fn new(domain: &Domain, h: f64) -> Result<Self, String> {
        let size = domain.size();
        // Pad the edge so that rounding in the cell index can never put two points closer
        // than h two cells apart.
        let mut inv_cell = Vec3::repeat(1.0 / (h * (1.0 + 1e-8)));
        let mut wrap = [None; 3];
        for k in 0..3 {
            if domain.periodic[k] {
                // Accept lengths a rounding error short of a whole number of cells; the
                // stretched edge is then >= h (1 - 1e-12).
                let n = (size[k] / h * (1.0 + 1e-12)).floor() as i64;
                if n < 3 {
                    return Err(format!(
                        "periodic axis {k} is {:.3e} m long, shorter than 3 support radii ({:.3e} m)",
                        size[k],
                        3.0 * h
                    ));
                }
                inv_cell[k] = n as f64 / size[k];
                wrap[k] = Some(n);
            }
        }
        Ok(Self {
            origin: domain.min,
            inv_cell,
            wrap,
        })
    }

    /// Integer cell coordinates of a position.
    #[inline(always)]
    pub fn cell(&self, x: &Vec3) -> [i64; 3] {
        let mut c = [0i64; 3];
        for (k, ck) in c.iter_mut().enumerate() {
            let v = ((x[k] - self.origin[k]) * self.inv_cell[k]).floor() as i64;
            *ck = match self.wrap[k] {
                Some(n) => v.rem_euclid(n),
                None => v,
            };
        }
        c
    }

    /// Key of a cell, applying periodic wrap; coordinates beyond the 21-bit range clamp.
    #[inline(always)]
    pub fn key(&self, c: [i64; 3]) -> u64 {
        let mut u = [0u64; 3];
        for k in 0..3 {
            let v = match self.wrap[k] {
                Some(n) => c[k].rem_euclid(n),
                None => c[k],
            };
            u[k] = (v + OFFSET).clamp(0, MAX_COORD) as u64;
        }
        morton(u)
    }

    /// Keys of the 27 cells around cell `c` (itself included).
    #[inline]
    pub fn neighbour_keys(&self, c: [i64; 3]) -> [u64; 27] {
        let mut out = [0u64; 27];
        let mut n = 0;
        for dz in -1..=1 {
            for dy in -1..=1 {
                for dx in -1..=1 {
                    out[n] = self.key([c[0] + dx, c[1] + dy, c[2] + dz]);
                    n += 1;
                }
            }
        }
        out
    }
}

/// Points binned by cell. Rebuilt with [`CellGrid::build`], reusing its buffers.
#[derive(Default, Debug, Clone)]
pub struct CellGrid {
    /// (cell key, point index), sorted.
    sorted: Vec<(u64, u32)>,
    /// Positions in sorted order (contiguous per cell, for cache-friendly scans).
    sorted_x: Vec<Vec3>,
    /// Key of each occupied cell, ascending.
    cell_key: Vec<u64>,
    /// Cell coordinates of each occupied cell.
    cell_coord: Vec<[i64; 3]>,
    /// Start of each cell's run in `sorted` (one extra entry at the end).
    cell_start: Vec<u32>,
    /// Cell index of each point.
    point_cell: Vec<u32>,
    /// Open-addressing table: (key, cell index); key EMPTY marks a free slot.
    table: Vec<(u64, u32)>,
    mask: usize,
    /// For static grids: which cells have an occupied cell among their 27 (see
    /// [`CellGrid::build_near_map`]).
    near: Option<NearMap>,
    /// Where the box of occupied cells is small enough: each cell's index by coordinates
    /// (see [`DenseIndex`]); empty otherwise.
    dense: DenseIndex,
}

/// At most this many box cells per point for a [`DenseIndex`] (32 B per point at most;
/// beyond it, a splash spread far, the hash table serves alone). The late coarse build-up
/// needs 4.6: 20 splats on a plate, 31 cells high.
const DENSE_CELLS_PER_POINT: usize = 8;

/// The cell index (u32::MAX: none) of every cell of the box of occupied cells grown by one,
/// so that a row's 27 lookups are 9 runs of 3 loads instead of 27 hash probes. Kept only
/// for non-periodic grids whose cells are all away from the key range's edge: there the
/// hash table finds exactly the cell of each coordinate, so both give the same rows.
#[derive(Default, Debug, Clone)]
struct DenseIndex {
    lo: [i64; 3],
    dims: [i64; 3],
    cell: Vec<u32>,
}

/// A bit per cell of a box of cells: set where an occupied cell is among the 27 around it.
#[derive(Default, Debug, Clone)]
struct NearMap {
    lo: [i64; 3],
    dims: [i64; 3],
    bits: Vec<u64>,
}

impl NearMap {
    fn index(&self, c: [i64; 3]) -> Option<usize> {
        let mut idx = 0i64;
        for ((&c, &lo), &dim) in c.iter().zip(&self.lo).zip(&self.dims) {
            let v = c - lo;
            if v < 0 || v >= dim {
                return None;
            }
            idx = idx * dim + v;
        }
        Some(idx as usize)
    }
}

impl CellGrid {
    /// Bins `x` into cells.
    pub fn build(&mut self, spec: &GridSpec, x: &[Vec3]) {
        self.build_parked(spec, x, |_| false);
    }

    /// Bins `x` into cells, except the points where `parked` holds: they go to one cell that
    /// sorts last and that no neighbour query finds (particles out of the simulation).
    pub fn build_parked(
        &mut self,
        spec: &GridSpec,
        x: &[Vec3],
        parked: impl Fn(usize) -> bool + Sync,
    ) {
        let n = x.len();
        crate::buffer::resize_exact(&mut self.sorted, n, (0, 0));
        self.sorted.par_iter_mut().enumerate().for_each(|(i, s)| {
            let key = if parked(i) {
                PARKED
            } else {
                spec.key(spec.cell(&x[i]))
            };
            *s = (key, i as u32)
        });
        self.sorted.par_sort_unstable();

        self.cell_key.clear();
        self.cell_coord.clear();
        self.cell_start.clear();
        crate::buffer::resize_exact(&mut self.point_cell, n, 0);
        for (s, &(key, i)) in self.sorted.iter().enumerate() {
            if self.cell_key.last() != Some(&key) {
                self.cell_key.push(key);
                self.cell_coord.push(spec.cell(&x[i as usize]));
                self.cell_start.push(s as u32);
            }
            self.point_cell[i as usize] = (self.cell_key.len() - 1) as u32;
        }
        self.cell_start.push(n as u32);
        crate::buffer::resize_exact(&mut self.sorted_x, n, Vec3::zeros());
        let sorted = &self.sorted;
        self.sorted_x
            .par_iter_mut()
            .enumerate()
            .for_each(|(s, xs)| *xs = x[sorted[s].1 as usize]);

        let cap = (2 * self.cell_key.len()).next_power_of_two().max(16);
        self.table.clear();
        self.table.resize(cap, (EMPTY, 0));
        self.mask = cap - 1;
        for (c, &key) in self.cell_key.iter().enumerate() {
            if key == PARKED {
                continue;
            }
            let mut slot = hash(key) & self.mask;
            while self.table[slot].0 != EMPTY {
                slot = (slot + 1) & self.mask;
            }
            self.table[slot] = (key, c as u32);
        }
        self.dense.cell.clear();
    }

    /// Whether row lookups go through the dense index, `DenseIndex` (else the hash table).
    pub fn has_dense_index(&self) -> bool {
        !self.dense.cell.is_empty()
    }

    /// Fills the dense index, `DenseIndex`, where it applies (see there), else leaves it empty: for a
    /// grid rebuilt and queried every step (the dynamic particles'). Call after a build.
    /// The walls' static grid takes a stricter limit ([`CellGrid::build_dense_within`]);
    /// temporary grids do without it.
    pub fn build_dense(&mut self, spec: &GridSpec) {
        self.build_dense_within(spec, DENSE_CELLS_PER_POINT);
    }

    /// [`CellGrid::build_dense`] where the box holds at most `per_point` cells per point.
    pub fn build_dense_within(&mut self, spec: &GridSpec, per_point: usize) {
        let d = &mut self.dense;
        d.cell.clear();
        let live = self.cell_key.iter().filter(|&&k| k != PARKED).count();
        if live == 0 || spec.wrap.iter().any(Option::is_some) {
            return;
        }
        let (mut lo, mut hi) = ([i64::MAX; 3], [i64::MIN; 3]);
        for c in &self.cell_coord[..live] {
            if near_key_edge(*c) {
                return;
            }
            for a in 0..3 {
                lo[a] = lo[a].min(c[a] - 1);
                hi[a] = hi[a].max(c[a] + 1);
            }
        }
        let dims = [hi[0] - lo[0] + 1, hi[1] - lo[1] + 1, hi[2] - lo[2] + 1];
        let cells = dims
            .iter()
            .try_fold(1usize, |m, &v| m.checked_mul(v as usize));
        let points = self.sorted.len().max(1024);
        match cells {
            Some(cells) if cells <= per_point * points => {
                (d.lo, d.dims) = (lo, dims);
                crate::buffer::resize_exact(&mut d.cell, cells, u32::MAX);
                d.cell.fill(u32::MAX);
                for (c, coord) in self.cell_coord[..live].iter().enumerate() {
                    let i = ((coord[2] - lo[2]) * dims[1] + (coord[1] - lo[1])) * dims[0]
                        + (coord[0] - lo[0]);
                    d.cell[i as usize] = c as u32;
                }
            }
            _ => {}
        }
    }

    /// Builds the map of cells that have an occupied cell among their 27, so that searches
    /// from far cells skip the 27 lookups (static grids in non-periodic domains).
    pub fn build_near_map(&mut self) {
        if self.cell_coord.is_empty() {
            return;
        }
        let (mut lo, mut hi) = ([i64::MAX; 3], [i64::MIN; 3]);
        for c in &self.cell_coord {
            for a in 0..3 {
                lo[a] = lo[a].min(c[a] - 1);
                hi[a] = hi[a].max(c[a] + 1);
            }
        }
        let dims = [hi[0] - lo[0] + 1, hi[1] - lo[1] + 1, hi[2] - lo[2] + 1];
        let n = (dims[0] * dims[1] * dims[2]) as usize;
        let mut map = NearMap {
            lo,
            dims,
            bits: vec![0; n.div_ceil(64)],
        };
        for c in &self.cell_coord {
            for d in 0..27i64 {
                let nc = [c[0] + d / 9 - 1, c[1] + (d / 3) % 3 - 1, c[2] + d % 3 - 1];
                let i = map.index(nc).expect("inside the dilated box");
                map.bits[i / 64] |= 1 << (i % 64);
            }
        }
        self.near = Some(map);
    }

    /// Whether an occupied cell may be among the 27 around the cell at `coord` (always true
    /// without a near map).
    #[inline]
    pub fn may_neighbour(&self, coord: [i64; 3]) -> bool {
        match &self.near {
            None => true,
            Some(m) => m
                .index(coord)
                .is_some_and(|i| m.bits[i / 64] & (1 << (i % 64)) != 0),
        }
    }

    /// Index of the occupied cell with `key`, if any.
    #[inline]
    pub fn find(&self, key: u64) -> Option<u32> {
        if self.table.is_empty() {
            return None;
        }
        let mut slot = hash(key) & self.mask;
        loop {
            let (k, c) = self.table[slot];
            if k == key {
                return Some(c);
            }
            if k == EMPTY {
                return None;
            }
            slot = (slot + 1) & self.mask;
        }
    }

    /// Number of occupied cells.
    pub fn cells(&self) -> usize {
        self.cell_key.len()
    }

    /// Coordinates of occupied cell `c`.
    pub fn cell_coord(&self, c: u32) -> [i64; 3] {
        self.cell_coord[c as usize]
    }

    /// Cell index of point `i`.
    #[inline]
    pub fn cell_of(&self, i: usize) -> u32 {
        self.point_cell[i]
    }

    /// (key, index) entries of cell `c`.
    #[inline]
    pub fn points_in(&self, c: u32) -> &[(u64, u32)] {
        let c = c as usize;
        &self.sorted[self.cell_start[c] as usize..self.cell_start[c + 1] as usize]
    }

    /// (positions, first sorted position, (key, index) entries) of cell `c`, in sorted
    /// order. After [`CellGrid::release_index`] the entries are empty and the point index of
    /// sorted position s is s.
    #[inline]
    pub fn cell_points(&self, c: u32) -> (&[Vec3], u32, &[(u64, u32)]) {
        let (a, b) = self.cell_span(c);
        self.span_points(a, b)
    }

    /// The sorted positions a..b of cell `c`'s points.
    #[inline]
    pub fn cell_span(&self, c: u32) -> (u32, u32) {
        let c = c as usize;
        (self.cell_start[c], self.cell_start[c + 1])
    }

    /// [`CellGrid::cell_points`] for the sorted positions a..b (of one or more cells).
    #[inline]
    pub fn span_points(&self, a: u32, b: u32) -> (&[Vec3], u32, &[(u64, u32)]) {
        let (a, b) = (a as usize, b as usize);
        let ids = if self.sorted.is_empty() {
            &[][..]
        } else {
            &self.sorted[a..b]
        };
        (&self.sorted_x[a..b], a as u32, ids)
    }

    /// For a static grid whose points are stored in sorted order (point index = sorted
    /// position), frees the (key, index) entries and the point-to-cell map.
    pub fn release_index(&mut self) {
        debug_assert!(self.z_order().enumerate().all(|(k, i)| k == i as usize));
        self.sorted = Vec::new();
        self.point_cell = Vec::new();
    }

    /// Positions in sorted order.
    pub fn sorted_positions(&self) -> &[Vec3] {
        &self.sorted_x
    }

    /// Point indices in Z-order of their cells (a permutation of 0..n).
    pub fn z_order(&self) -> impl Iterator<Item = u32> + '_ {
        self.sorted.iter().map(|&(_, i)| i)
    }

    /// Occupied cells of `self` around the cell at `coord` (u32::MAX where none).
    #[inline]
    pub fn neighbour_row(&self, spec: &GridSpec, coord: [i64; 3]) -> [u32; 27] {
        let mut row = [u32::MAX; 27];
        if self.cell_key.is_empty() {
            return row;
        }
        if !self.dense.cell.is_empty() {
            self.dense_row(coord, &mut row);
            return row;
        }
        for (r, k) in row.iter_mut().zip(spec.neighbour_keys(coord)) {
            *r = self.find(k).unwrap_or(u32::MAX);
        }
        // Beyond the key range cells clamp onto each other: drop repeated cells.
        if coord
            .iter()
            .any(|&v| v + OFFSET <= 0 || v + OFFSET >= MAX_COORD)
        {
            for a in 1..27 {
                if row[..a].contains(&row[a]) {
                    row[a] = u32::MAX;
                }
            }
        }
        row
    }

    /// As [`CellGrid::neighbour_row`], taking the cells the row `prev` around `prev_coord`
    /// already holds (those within one cell of both) instead of looking them up again: in
    /// Z-order a run's cell mostly neighbours the last one (a step along x: 18 of 27 known).
    #[inline]
    pub fn neighbour_row_after(
        &self,
        spec: &GridSpec,
        coord: [i64; 3],
        prev_coord: [i64; 3],
        prev: &[u32; 27],
    ) -> [u32; 27] {
        let d = [
            coord[0] - prev_coord[0],
            coord[1] - prev_coord[1],
            coord[2] - prev_coord[2],
        ];
        if d.iter().any(|&v| v.abs() > 2)
            || !self.dense.cell.is_empty()
            || self.cell_key.is_empty()
            || near_key_edge(coord)
            || near_key_edge(prev_coord)
        {
            return self.neighbour_row(spec, coord);
        }
        let mut row = [u32::MAX; 27];
        let mut n = 0;
        for dz in -1..=1i64 {
            for dy in -1..=1i64 {
                for dx in -1..=1i64 {
                    // The same cell's offset from the previous centre.
                    let (px, py, pz) = (dx + d[0], dy + d[1], dz + d[2]);
                    row[n] = if px.abs() <= 1 && py.abs() <= 1 && pz.abs() <= 1 {
                        prev[((pz + 1) * 9 + (py + 1) * 3 + (px + 1)) as usize]
                    } else {
                        self.find(spec.key([coord[0] + dx, coord[1] + dy, coord[2] + dz]))
                            .unwrap_or(u32::MAX)
                    };
                    n += 1;
                }
            }
        }
        row
    }

    /// The row around `coord` from the dense index (cells outside its box: none).
    #[inline]
    fn dense_row(&self, coord: [i64; 3], row: &mut [u32; 27]) {
        let d = &self.dense;
        let x0 = coord[0] - 1 - d.lo[0];
        let inside_x = x0 >= 0 && x0 + 3 <= d.dims[0];
        let mut n = 0;
        for dz in -1..=1i64 {
            for dy in -1..=1i64 {
                let (y, z) = (coord[1] + dy - d.lo[1], coord[2] + dz - d.lo[2]);
                if y >= 0 && y < d.dims[1] && z >= 0 && z < d.dims[2] {
                    let base = (z * d.dims[1] + y) * d.dims[0];
                    if inside_x {
                        let b = (base + x0) as usize;
                        row[n..n + 3].copy_from_slice(&d.cell[b..b + 3]);
                    } else {
                        for dx in 0..3 {
                            let x = x0 + dx;
                            if x >= 0 && x < d.dims[0] {
                                row[n + dx as usize] = d.cell[(base + x) as usize];
                            }
                        }
                    }
                }
                n += 3;
            }
        }
    }

    /// Occupied cells of `self` around each occupied cell of `of` (u32::MAX where none),
    /// written into `out` (one row per cell of `of`).
    pub fn neighbour_cells_of(&self, spec: &GridSpec, of: &CellGrid, out: &mut Vec<[u32; 27]>) {
        out.resize(of.cells(), [u32::MAX; 27]);
        out.par_iter_mut()
            .enumerate()
            .for_each(|(c, row)| *row = self.neighbour_row(spec, of.cell_coord[c]));
    }

    /// Bytes held by the grid's buffers.
    pub fn heap_bytes(&self) -> usize {
        self.sorted.capacity() * 16
            + self.sorted_x.capacity() * 24
            + self.cell_key.capacity() * 8
            + self.cell_coord.capacity() * 24
            + self.cell_start.capacity() * 4
            + self.point_cell.capacity() * 4
            + self.table.capacity() * 16
            + self.near.as_ref().map_or(0, |m| m.bits.capacity() * 8)
            + self.dense.cell.capacity() * 4
    }
}

/// Whether cell coordinates are within two cells of the key range's edge, where cells beyond
/// it clamp onto each other (the neighbour relation is then not symmetric).
#[inline]
pub(super) fn near_key_edge(c: [i64; 3]) -> bool {
    c.iter()
        .any(|&v| v + OFFSET <= 1 || v + OFFSET >= MAX_COORD - 1)
}

#[inline(always)]
fn hash(key: u64) -> usize {
    (key.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 20) as usize
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::SplitMix64;

    /// The dense index gives bitwise the hash table's rows, fresh and reused, for every
    /// occupied cell and for coordinates around and beyond the box (where it finds none),
    /// and a box past the size limit falls back to the table.
    #[test]
    fn dense_rows_are_the_hash_rows() {
        let h = 0.1;
        let domain = Domain {
            min: Vec3::new(-100.0, -100.0, -100.0),
            max: Vec3::new(100.0, 100.0, 100.0),
            periodic: [false; 3],
        };
        let spec = GridSpec::new(&domain, h).unwrap();
        let mut rng = SplitMix64(7);
        // A slab with holes: occupied and empty cells inside the box.
        let x: Vec<Vec3> = (0..3000)
            .map(|_| {
                let v = Vec3::new(rng.unit(), rng.unit(), 0.3 * rng.unit());
                v * 0.8 - Vec3::new(0.4, 0.4, 0.1)
            })
            .collect();
        let mut grid = CellGrid::default();
        grid.build(&spec, &x);
        grid.build_dense(&spec);
        assert!(
            !grid.dense.cell.is_empty(),
            "the slab's box is within the limit"
        );
        let mut hash = grid.clone();
        hash.dense = DenseIndex::default();
        let mut coords: Vec<[i64; 3]> = grid.cell_coord.clone();
        for c in &grid.cell_coord {
            for d in [-3i64, -2, 2, 3] {
                coords.push([c[0] + d, c[1], c[2]]);
                coords.push([c[0], c[1] + d, c[2] - d]);
            }
        }
        coords.push([1000, 0, 0]);
        let mut prev: Option<([i64; 3], [u32; 27], [u32; 27])> = None;
        for &c in &coords {
            let (a, b) = (grid.neighbour_row(&spec, c), hash.neighbour_row(&spec, c));
            assert_eq!(a, b, "row at {c:?}");
            if let Some((pc, pa, pb)) = prev {
                let a = grid.neighbour_row_after(&spec, c, pc, &pa);
                let b = hash.neighbour_row_after(&spec, c, pc, &pb);
                assert_eq!(a, b, "row at {c:?} after {pc:?}");
            }
            prev = Some((c, a, b));
        }
        // One point far away: the box exceeds DENSE_CELLS_PER_POINT cells per point.
        let mut far = x.clone();
        far.push(Vec3::new(50.0, 50.0, 50.0));
        grid.build(&spec, &far);
        grid.build_dense(&spec);
        assert!(
            grid.dense.cell.is_empty(),
            "a far point's box falls back to the table"
        );
    }
}
