//! The simulation domain: an axis-aligned box, optionally periodic along each axis.

use crate::Vec3;

/// Axis-aligned domain \[m\]. Along a periodic axis, positions wrap into `[min, max)` and
/// distances use the minimum image.
#[derive(Clone, Copy, Debug)]
pub struct Domain {
    /// Lower corner \[m\].
    pub min: Vec3,
    /// Upper corner \[m\].
    pub max: Vec3,
    /// Periodic axes.
    pub periodic: [bool; 3],
}

impl Domain {
    /// Edge lengths \[m\].
    pub fn size(&self) -> Vec3 {
        self.max - self.min
    }

    /// Whether any axis is periodic.
    pub fn any_periodic(&self) -> bool {
        self.periodic.iter().any(|&p| p)
    }

    /// x_a - x_b, taking the minimum image along periodic axes.
    #[inline(always)]
    pub fn delta(&self, a: &Vec3, b: &Vec3) -> Vec3 {
        let mut d = a - b;
        if self.any_periodic() {
            let l = self.size();
            for k in 0..3 {
                if self.periodic[k] {
                    d[k] -= l[k] * (d[k] / l[k]).round();
                }
            }
        }
        d
    }

    /// Wraps a position into the domain along periodic axes.
    #[inline]
    pub fn wrap(&self, x: &mut Vec3) {
        for k in 0..3 {
            if self.periodic[k] {
                let l = self.max[k] - self.min[k];
                let mut y = (x[k] - self.min[k]).rem_euclid(l);
                if y >= l {
                    y = 0.0;
                }
                x[k] = self.min[k] + y;
            }
        }
    }

    /// Whether x lies inside the domain (closed box).
    pub fn contains(&self, x: &Vec3) -> bool {
        (0..3).all(|k| x[k] >= self.min[k] && x[k] <= self.max[k])
    }
}
