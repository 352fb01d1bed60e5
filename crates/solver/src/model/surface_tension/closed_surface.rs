//! A closed free surface pulls its fluid with no net force.
//!
//! For a uniform sigma the capillary force integrates to zero over any closed surface,
//! oint sigma kappa n dA = 0 (the surface divergence theorem): a free droplet does not
//! accelerate by its own surface tension. Neither discrete form keeps it (its force is per
//! particle, not pairwise): on the droplet at rest (R = 10 mm, sigma = 1 N/m, smoke) the
//! net CSS force wanders at about 5e-4 of the force's magnitude, and the droplet drifted
//! off at 14 mm/s after 1 s (the CSF: 10 mm/s), nine tenths of its kinetic energy in the
//! drift. splat's correction: per connected set of surface particles (those the stage
//! gives a force, linked by the fluid neighbour lists) that no boundary or rigid particle
//! touches, the mean acceleration F / M (F = sum_i m_i a_i over the set, M its mass) is
//! taken from each: the set keeps its shape forces and loses its drift. A surface touching
//! a wall or a frozen particle keeps its net force, which its contact line balances. The
//! torque is not corrected. Weighting the correction by the interface's delta V_i |m_i|
//! instead put it on the rims of the Taylor-Culick sheet 4 spacings thick, which tore (the
//! largest part 0.53 of it).

use crate::Vec3;
use crate::state::Phase;

/// No surface particle (union-find).
const NONE: u32 = u32::MAX;

/// The union-find of the surface particles and the per-surface sums (kept between steps,
/// so nothing is allocated per step).
#[derive(Debug, Default)]
pub struct ClosedSurfaces {
    /// Per particle: its parent in the union-find (`NONE`: no surface particle).
    parent: Vec<u32>,
    /// Per root: the surface's net force [N].
    net: Vec<Vec3>,
    /// Per root: the surface particles' mass [kg].
    mass: Vec<f64>,
    /// Per particle, then per root: whether a boundary or rigid particle touches it.
    touches: Vec<bool>,
}

impl ClosedSurfaces {
    /// Bytes held.
    pub fn heap_bytes(&self) -> usize {
        crate::buffer::bytes(&self.parent)
            + crate::buffer::bytes(&self.net)
            + crate::buffer::bytes(&self.mass)
            + crate::buffer::bytes(&self.touches)
    }

    /// The root of `i`, halving the path on the way.
    #[inline(always)]
    fn find(&mut self, mut i: u32) -> u32 {
        while self.parent[i as usize] != i {
            let up = self.parent[self.parent[i as usize] as usize];
            self.parent[i as usize] = up;
            i = up;
        }
        i
    }

    /// Removes each closed free surface's mean acceleration from `accel`, the capillary
    /// accelerations of one stage (zero: no surface particle). Serial and in index order:
    /// bitwise the same on any thread count.
    pub fn remove_net_force(
        &mut self,
        p: &crate::state::ParticleSet,
        nb: &crate::neighbour::Neighbours,
        accel: &mut [Vec3],
    ) {
        let n = p.live();
        crate::buffer::resize_exact(&mut self.parent, n, NONE);
        crate::buffer::resize_exact(&mut self.net, n, Vec3::zeros());
        crate::buffer::resize_exact(&mut self.mass, n, 0.0);
        crate::buffer::resize_exact(&mut self.touches, n, false);
        for (i, a) in accel.iter().enumerate().take(n) {
            let surface = *a != Vec3::zeros();
            self.parent[i] = if surface { i as u32 } else { NONE };
            self.net[i] = Vec3::zeros();
            self.mass[i] = 0.0;
        }
        for i in 0..n {
            if self.parent[i] == NONE {
                continue;
            }
            let mut touches = !nb.boundary.of(i).0.is_empty();
            for &j in nb.fluid.of(i).0 {
                touches |= p.phase[j as usize] == Phase::Rigid;
                if j as usize > i && self.parent[j as usize] != NONE {
                    let (a, b) = (self.find(i as u32), self.find(j));
                    // The smaller index roots the set: the same roots in any order.
                    if a != b {
                        self.parent[a.max(b) as usize] = a.min(b);
                    }
                }
            }
            self.touches[i] = touches;
        }
        // Per root: the set's net force, its mass and whether anything touches it.
        for (i, a) in accel.iter().enumerate().take(n) {
            if self.parent[i] != NONE {
                let r = self.find(i as u32) as usize;
                self.net[r] += a * p.mass[i];
                self.mass[r] += p.mass[i];
                let t = self.touches[i];
                self.touches[r] |= t;
            }
        }
        for (i, a) in accel.iter_mut().enumerate().take(n) {
            if self.parent[i] != NONE {
                let r = self.find(i as u32) as usize;
                if !self.touches[r] {
                    *a -= self.net[r] / self.mass[r];
                }
            }
        }
    }
}
