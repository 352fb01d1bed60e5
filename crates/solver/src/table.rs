//! Piecewise-linear material tables: h(T), lambda(T).
//!
//! A [`Table`] interpolates linearly between its points. Beyond them h(T) continues with
//! the end slopes (a constant heat capacity) and lambda(T) holds its end values (see
//! [`Extend`]). A
//! strictly increasing table has the exact inverse [`Table::inverse`]: the same points with
//! the axes swapped, so T(h(T)) = T to rounding, across a latent-heat segment too.

/// What a table does outside its points.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Extend {
    /// Continue the first and last segments' slopes (enthalpy: constant heat capacity).
    Linear,
    /// Hold the first and last values (conductivity).
    Constant,
}

/// y(x) through points with strictly increasing x.
#[derive(Clone, Debug, PartialEq)]
pub struct Table {
    x: Vec<f64>,
    y: Vec<f64>,
    extend: Extend,
    /// Where a segment search starts: see [`Bins`].
    bins: Bins,
}

/// Uniform bins over [x_0, x_last] (BINS_PER_SEGMENT per segment): each holds the segment
/// of its left edge, from which [`Table::segment`] steps to the argument's segment in a
/// step or two instead of bisecting (three lookups per particle per step in the heat
/// stage). The steps make the result exact whatever the bins' rounding: bitwise the
/// bisection's.
#[derive(Clone, Debug, PartialEq, Default)]
struct Bins {
    x0: f64,
    inv_width: f64,
    start: Vec<u32>,
}

const BINS_PER_SEGMENT: usize = 4;

/// Why a table was rejected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TableError {
    /// Fewer than one point, or x and y of different lengths.
    #[error("a table needs at least one point and as many x as y values")]
    Shape,
    /// A value is NaN or infinite.
    #[error("value {index} is not finite")]
    NotFinite {
        /// Index of the point.
        index: usize,
    },
    /// x does not increase strictly at `index`.
    #[error("x must increase strictly: point {index} does not")]
    NotIncreasing {
        /// Index of the offending point.
        index: usize,
    },
    /// y does not increase strictly at `index` (only for an invertible table).
    #[error("y must increase strictly (monotone enthalpy): point {index} does not")]
    NotMonotone {
        /// Index of the offending point.
        index: usize,
    },
}

impl Table {
    /// A table through (x\[k\], y\[k\]).
    pub fn new(x: Vec<f64>, y: Vec<f64>, extend: Extend) -> Result<Self, TableError> {
        if x.is_empty() || x.len() != y.len() {
            return Err(TableError::Shape);
        }
        for (k, (a, b)) in x.iter().zip(&y).enumerate() {
            if !a.is_finite() || !b.is_finite() {
                return Err(TableError::NotFinite { index: k });
            }
        }
        if let Some(k) = (1..x.len()).find(|&k| x[k] <= x[k - 1]) {
            return Err(TableError::NotIncreasing { index: k });
        }
        if extend == Extend::Linear && x.len() < 2 {
            return Err(TableError::Shape);
        }
        Ok(Self::with_bins(x, y, extend))
    }

    /// The table with its [`Bins`] (none for a single point).
    fn with_bins(x: Vec<f64>, y: Vec<f64>, extend: Extend) -> Self {
        let mut t = Self {
            x,
            y,
            extend,
            bins: Bins::default(),
        };
        let n = t.x.len();
        if n >= 2 {
            let (x0, span) = (t.x[0], t.x[n - 1] - t.x[0]);
            let count = BINS_PER_SEGMENT * (n - 1);
            let width = span / count as f64;
            let start = (0..count)
                .map(|b| t.bisect(x0 + b as f64 * width) as u32)
                .collect();
            t.bins = Bins {
                x0,
                inv_width: count as f64 / span,
                start,
            };
        }
        t
    }

    /// A strictly increasing table (h(T)), so that [`Table::inverse`] exists.
    pub fn monotone(x: Vec<f64>, y: Vec<f64>) -> Result<Self, TableError> {
        let t = Self::new(x, y, Extend::Linear)?;
        if let Some(k) = (1..t.y.len()).find(|&k| t.y[k] <= t.y[k - 1]) {
            return Err(TableError::NotMonotone { index: k });
        }
        Ok(t)
    }

    /// A constant y.
    pub fn constant(y: f64) -> Self {
        Self::with_bins(vec![0.0], vec![y], Extend::Constant)
    }

    /// The table's points.
    pub fn points(&self) -> (&[f64], &[f64]) {
        (&self.x, &self.y)
    }

    /// Segment index k with x in [x_k, x_{k+1}] (clamped to the end segments).
    #[inline]
    fn segment(&self, x: f64) -> usize {
        let b = &self.bins;
        let f = (x - b.x0) * b.inv_width;
        // In range (NaN is not): start at the bin's segment, step down while its start
        // lies above x, then up while the next one does not: the last k with x_k <= x,
        // clamped to the end segments, as the bisection gives.
        if f >= 0.0 && f < b.start.len() as f64 {
            let xs = &self.x;
            let mut k = b.start[f as usize] as usize;
            while k > 0 && xs[k] > x {
                k -= 1;
            }
            while k + 2 < xs.len() && xs[k + 1] <= x {
                k += 1;
            }
            return k;
        }
        self.bisect(x)
    }

    /// [`Table::segment`] by bisection.
    fn bisect(&self, x: f64) -> usize {
        let n = self.x.len();
        // partition_point: the first index whose x exceeds the argument.
        self.x.partition_point(|&a| a <= x).clamp(1, n - 1) - 1
    }

    /// y(x).
    pub fn eval(&self, x: f64) -> f64 {
        let n = self.x.len();
        if n == 1 {
            return self.y[0];
        }
        if self.extend == Extend::Constant {
            if x <= self.x[0] {
                return self.y[0];
            }
            if x >= self.x[n - 1] {
                return self.y[n - 1];
            }
        }
        let k = self.segment(x);
        let (x0, x1, y0, y1) = (self.x[k], self.x[k + 1], self.y[k], self.y[k + 1]);
        y0 + (y1 - y0) * ((x - x0) / (x1 - x0))
    }

    /// dy/dx at x (the segment's slope; 0 beyond a constant table's ends).
    pub fn slope(&self, x: f64) -> f64 {
        let n = self.x.len();
        if n == 1 || (self.extend == Extend::Constant && (x < self.x[0] || x > self.x[n - 1])) {
            return 0.0;
        }
        let k = self.segment(x);
        (self.y[k + 1] - self.y[k]) / (self.x[k + 1] - self.x[k])
    }

    /// The inverse table x(y) of a [`Table::monotone`] table (same points, axes swapped).
    pub fn inverse(&self) -> Self {
        Self::with_bins(self.y.clone(), self.x.clone(), self.extend)
    }

    /// Heap bytes held.
    pub fn heap_bytes(&self) -> usize {
        16 * self.x.capacity() + 4 * self.bins.start.capacity()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolates_extends_and_rejects() {
        let t = Table::monotone(vec![300.0, 400.0, 500.0], vec![0.0, 1e5, 3e5]).unwrap();
        assert_eq!(t.eval(350.0), 5e4);
        assert_eq!(t.eval(200.0), -1e5);
        assert_eq!(t.eval(600.0), 5e5);
        assert_eq!(t.slope(450.0), 2e3);
        let k = Table::new(vec![300.0, 500.0], vec![10.0, 20.0], Extend::Constant).unwrap();
        assert_eq!(k.eval(100.0), 10.0);
        assert_eq!(k.eval(900.0), 20.0);
        assert_eq!(k.eval(400.0), 15.0);
        assert_eq!(
            Table::monotone(vec![1.0, 2.0], vec![5.0, 5.0]),
            Err(TableError::NotMonotone { index: 1 })
        );
        assert_eq!(
            Table::new(vec![1.0, 1.0], vec![5.0, 6.0], Extend::Constant),
            Err(TableError::NotIncreasing { index: 1 })
        );
        assert_eq!(Table::constant(3.0).eval(-7.0), 3.0);
    }

    proptest::proptest! {
        /// The binned segment search is the bisection's, for arguments on the points, an ulp
        /// either side, between them, beyond the ends and NaN; so eval, slope and the
        /// inverse are bitwise what they were.
        #[test]
        fn binned_segments_are_the_bisection_ones(
            gaps in proptest::collection::vec(1e-6f64..1e3, 1..60),
            x0 in -1e3f64..1e4,
            fractions in proptest::collection::vec(-0.2f64..1.2, 0..40),
        ) {
            let mut x = vec![x0];
            for g in &gaps {
                x.push(x.last().unwrap() + g);
            }
            let y: Vec<f64> = (0..x.len()).map(|k| k as f64).collect();
            let t = Table::monotone(x.clone(), y).unwrap();
            let (lo, hi) = (x[0], x[x.len() - 1]);
            let mut args: Vec<f64> = x.iter().flat_map(|&v| [v, v.next_up(), v.next_down()]).collect();
            args.extend(fractions.iter().map(|f| lo + f * (hi - lo)));
            args.extend([f64::NAN, f64::INFINITY, f64::NEG_INFINITY, -1e300, 1e300]);
            for a in args {
                proptest::prop_assert_eq!(t.segment(a), t.bisect(a), "x = {}", a);
            }
            let inv = t.inverse();
            for k in 0..x.len() {
                proptest::prop_assert_eq!(inv.segment(k as f64 + 0.5), inv.bisect(k as f64 + 0.5));
            }
        }
    }
}
