//! A closed free surface pulls its fluid with no net force and no net torque.
//!
//! For a uniform sigma the capillary force integrates to zero over any closed surface,
//! oint sigma kappa n dA = 0, and so does its moment, oint x × sigma kappa n dA = 0 (the
//! surface divergence theorem): a free droplet neither accelerates nor spins up by its own
//! surface tension. Neither discrete form keeps either (its force is per particle, not
//! pairwise): on the droplet at rest (R = 10 mm, sigma = 1 N/m, smoke) the net CSS force
//! wandered at about 5e-4 of the force's magnitude and the droplet drifted off at 14 mm/s
//! after 1 s (the CSF: 10 mm/s); with the drift removed it still turned at 0.27 rad/s.
//! splat's correction: per connected set of surface particles (those the stage gives a
//! force, linked by the fluid neighbour lists) that no boundary or rigid particle touches,
//! the rigid-body part of the force is taken out: each particle loses the set's mean
//! acceleration F / M and the angular acceleration alpha × q_i, alpha = I^-1 tau (tau the
//! torque and I the inertia tensor of the set's particles about their centre of mass, q_i
//! a particle's offset from it). The set keeps its shape forces. A surface touching a wall
//! or a frozen particle keeps its net force and torque, which its contact line balances.
//! In a periodic domain a set may wrap around an axis, where its moment is not defined:
//! there only the net force is removed. Weighting the correction by the interface's delta
//! V_i |m_i| instead of the mass put it on the rims of the Taylor-Culick sheet 4 spacings
//! thick, which tore (the largest part 0.53 of it).

use crate::Vec3;
use crate::domain::Domain;
use crate::state::Phase;
use nalgebra::Matrix3;

/// No surface particle (union-find).
const NONE: u32 = u32::MAX;

/// Eigenvalues of a set's inertia tensor below this fraction of its largest are not
/// inverted (a line of particles does not turn about itself).
const INERTIA_CUTOFF: f64 = 1e-9;

/// The sums of one connected surface.
#[derive(Debug, Clone, Copy)]
struct SurfaceSums {
    /// Its net force [N].
    net: Vec3,
    /// Its particles' mass [kg].
    mass: f64,
    /// Sum of m_i (x_i - x_root) [kg m], then the centre of mass's offset from the root [m].
    centre: Vec3,
    /// Torque about the centre of mass [N m].
    torque: Vec3,
    /// Inertia tensor about the centre of mass [kg m^2].
    inertia: Matrix3<f64>,
    /// Whether a boundary or rigid particle touches it.
    touches: bool,
    /// Angular acceleration removed [1/s^2].
    spin: Vec3,
}

/// The union-find of the surface particles and the per-surface sums (kept between steps,
/// so nothing is allocated per step once they have grown).
#[derive(Debug, Default)]
pub struct ClosedSurfaces {
    /// Per particle: its parent in the union-find (`NONE`: no surface particle).
    parent: Vec<u32>,
    /// Per particle: whether a boundary or rigid particle touches it; then, per root, its
    /// surface's index in `sets`.
    slot: Vec<u32>,
    /// Per surface: its sums.
    sets: Vec<SurfaceSums>,
}

impl ClosedSurfaces {
    /// Bytes held.
    pub fn heap_bytes(&self) -> usize {
        crate::buffer::bytes(&self.parent)
            + crate::buffer::bytes(&self.slot)
            + crate::buffer::bytes(&self.sets)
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

    /// Removes each closed free surface's rigid-body acceleration (mean and, outside
    /// periodic domains, rotation) from `accel`, the capillary accelerations of one stage
    /// (zero: no surface particle). Serial and in index order: bitwise the same on any
    /// thread count.
    pub fn remove_net_force_and_torque(
        &mut self,
        p: &crate::state::ParticleSet,
        nb: &crate::neighbour::Neighbours,
        domain: &Domain,
        accel: &mut [Vec3],
    ) {
        let n = p.live();
        crate::buffer::resize_exact(&mut self.parent, n, NONE);
        crate::buffer::resize_exact(&mut self.slot, n, 0);
        for (i, a) in accel.iter().enumerate().take(n) {
            let surface = *a != Vec3::zeros();
            self.parent[i] = if surface { i as u32 } else { NONE };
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
                    // The smaller index roots the set: the same roots in any order, and
                    // each set's root is its first particle.
                    if a != b {
                        self.parent[a.max(b) as usize] = a.min(b);
                    }
                }
            }
            self.slot[i] = touches as u32;
        }
        // Per surface: the net force, the mass, the centre of mass and what touches it.
        self.sets.clear();
        for (i, a) in accel.iter().enumerate().take(n) {
            if self.parent[i] == NONE {
                continue;
            }
            let touches = self.slot[i] != 0;
            let r = self.find(i as u32) as usize;
            if r == i {
                self.slot[i] = self.sets.len() as u32;
                self.sets.push(SurfaceSums {
                    net: Vec3::zeros(),
                    mass: 0.0,
                    centre: Vec3::zeros(),
                    torque: Vec3::zeros(),
                    inertia: Matrix3::zeros(),
                    touches: false,
                    spin: Vec3::zeros(),
                });
            }
            let s = &mut self.sets[self.slot[r] as usize];
            s.net += a * p.mass[i];
            s.mass += p.mass[i];
            s.centre += domain.delta(&p.x[i], &p.x[r]) * p.mass[i];
            s.touches |= touches;
        }
        let turn = !domain.any_periodic();
        for s in &mut self.sets {
            s.centre /= s.mass;
        }
        // Per surface: the torque and inertia about its centre of mass.
        if turn {
            for (i, a) in accel.iter().enumerate().take(n) {
                if self.parent[i] == NONE {
                    continue;
                }
                let r = self.find(i as u32) as usize;
                let s = &mut self.sets[self.slot[r] as usize];
                let q = domain.delta(&p.x[i], &p.x[r]) - s.centre;
                s.torque += q.cross(&(a * p.mass[i]));
                s.inertia +=
                    (Matrix3::identity() * q.norm_squared() - q * q.transpose()) * p.mass[i];
            }
            for s in &mut self.sets {
                s.spin = inverse_on_range(&s.inertia) * s.torque;
            }
        }
        for (i, a) in accel.iter_mut().enumerate().take(n) {
            if self.parent[i] == NONE {
                continue;
            }
            let r = self.find(i as u32) as usize;
            let s = &self.sets[self.slot[r] as usize];
            if !s.touches {
                *a -= s.net / s.mass;
                if turn {
                    let q = domain.delta(&p.x[i], &p.x[r]) - s.centre;
                    *a -= s.spin.cross(&q);
                }
            }
        }
    }
}

/// The inverse of a symmetric positive semi-definite matrix on the span of its
/// eigenvectors with eigenvalues above [`INERTIA_CUTOFF`] of the largest (zero elsewhere).
fn inverse_on_range(m: &Matrix3<f64>) -> Matrix3<f64> {
    let e = m.symmetric_eigen();
    let top = e.eigenvalues.max();
    let mut inv = Matrix3::zeros();
    if top <= 0.0 {
        return inv;
    }
    for k in 0..3 {
        let l = e.eigenvalues[k];
        if l > INERTIA_CUTOFF * top {
            let v = e.eigenvectors.column(k);
            inv += v * v.transpose() / l;
        }
    }
    inv
}
