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
}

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
    /// A table through (x[k], y[k]).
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
        Ok(Self { x, y, extend })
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
        Self {
            x: vec![0.0],
            y: vec![y],
            extend: Extend::Constant,
        }
    }

    /// The table's points.
    pub fn points(&self) -> (&[f64], &[f64]) {
        (&self.x, &self.y)
    }

    /// Segment index k with x in [x_k, x_{k+1}] (clamped to the end segments).
    fn segment(&self, x: f64) -> usize {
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
        Self {
            x: self.y.clone(),
            y: self.x.clone(),
            extend: self.extend,
        }
    }

    /// Heap bytes held.
    pub fn heap_bytes(&self) -> usize {
        16 * self.x.capacity()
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
}
