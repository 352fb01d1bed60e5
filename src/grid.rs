//! A hash grid of points for the runner's one-off neighbour queries (metrics, set-up
//! checks): cells of a given side, and the entries of the 27 cells around a point. The
//! solver's per-step search is `splat_solver::neighbour`; this is for queries made once.

use std::collections::HashMap;

use splat_solver::Vec3;

/// Entries binned by the cell (of side `cell`) of their point.
pub struct HashGrid<T> {
    cell: f64,
    map: HashMap<(i64, i64, i64), Vec<T>>,
}

impl<T> HashGrid<T> {
    /// An empty grid of cell side `cell` \[m\].
    pub fn new(cell: f64) -> Self {
        Self {
            cell,
            map: HashMap::new(),
        }
    }

    fn key(&self, p: &Vec3) -> (i64, i64, i64) {
        (
            (p.x / self.cell).floor() as i64,
            (p.y / self.cell).floor() as i64,
            (p.z / self.cell).floor() as i64,
        )
    }

    /// Adds `v` at point `p`.
    pub fn insert(&mut self, p: &Vec3, v: T) {
        let k = self.key(p);
        self.map.entry(k).or_default().push(v);
    }

    /// The entries of the 27 cells around `p` (every entry within one cell side of it).
    pub fn near(&self, p: &Vec3) -> impl Iterator<Item = &T> {
        let (a, b, c) = self.key(p);
        (-1..=1)
            .flat_map(move |da| {
                (-1..=1).flat_map(move |db| (-1..=1).map(move |dc| (a + da, b + db, c + dc)))
            })
            .filter_map(|k| self.map.get(&k))
            .flatten()
    }
}
