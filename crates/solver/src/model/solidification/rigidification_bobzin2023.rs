//! Rigidification of frozen particles.
//!
//! The seed (Bobzin et al. 2023, Eq. 6 and the text after it): a particle below the solidus
//! T_l - dT_l is removed from the fluid solve and treated as rigid for the rest of the run,
//! while still conducting heat. Here it becomes `Phase::Rigid` with zero velocity: the
//! pressure solve mirrors pressure at it like at a wall, viscosity, surface tension and XSPH
//! skip it, and it never moves again. Its partners among rigid and boundary particles are
//! static from then on, so they are recorded once, when it freezes, from that step's lists
//! (by stable particle id; the neighbour search lists only a rigid particle's fluid
//! neighbours). Each pair is recorded on both sides with the same gradient factor, so the
//! conduction over them stays antisymmetric.

use crate::neighbour::Neighbours;
use crate::stage::StateValue;
use crate::state::{ParticleSet, Phase};

/// One static partner: its id (rigid partners) or boundary index, and the pair's gradient
/// factor (dW/dr)/r [m^-5] stored in single precision (8 B a contact instead of 12: the
/// coarse build-up holds millions of them). Both sides of a pair store the same rounded
/// value, so the conduction over them stays antisymmetric and the enthalpy exact. The
/// rounding is 6e-8 per pair; a long wave's pair differences nearly cancel, and its decay
/// rate moves by 5.5e-5 (test `frozen_lattice_conducts_like_the_fluid_one`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contact {
    /// Partner id (rigid lists) or boundary index (boundary lists).
    pub j: u32,
    /// Gradient factor (dW/dr)/r [m^-5].
    pub gf: f32,
}

/// Static partners of rigid particles, by particle id. Only rigid particles hold lists
/// (through `slot`): most ids late in a build-up are escaped or still fluid.
#[derive(Clone, Debug, Default)]
pub struct RigidContacts {
    /// Per particle id: its place in `rigid` and `boundary` (u32::MAX: none yet).
    slot: Vec<u32>,
    /// Rigid partners, per slot.
    rigid: Vec<Vec<Contact>>,
    /// Boundary partners, per slot.
    boundary: Vec<Vec<Contact>>,
}

/// A rigid list gains one entry per partner that freezes later: it grows by this many
/// entries at a time rather than doubling.
const LIST_GROWTH: usize = 8;

const NO_SLOT: u32 = u32::MAX;

impl RigidContacts {
    /// The rigid partners of particle `id` (empty if it is not rigid).
    #[inline]
    pub fn rigid_of(&self, id: usize) -> &[Contact] {
        self.lists_of(id).map_or(&[], |s| &self.rigid[s])
    }

    /// The boundary partners of particle `id` (empty if it is not rigid).
    #[inline]
    pub fn boundary_of(&self, id: usize) -> &[Contact] {
        self.lists_of(id).map_or(&[], |s| &self.boundary[s])
    }

    #[inline]
    fn lists_of(&self, id: usize) -> Option<usize> {
        match self.slot.get(id) {
            Some(&s) if s != NO_SLOT => Some(s as usize),
            _ => None,
        }
    }

    /// The slot of `id`, opened if it has none.
    fn slot_mut(&mut self, id: usize) -> usize {
        if self.slot.len() <= id {
            // Amortised growth: ids freeze in no order, and exact growth reallocated the
            // map at every new highest id.
            self.slot.resize(id + 1, NO_SLOT);
        }
        if self.slot[id] == NO_SLOT {
            self.slot[id] = self.rigid.len() as u32;
            self.rigid.push(Vec::new());
            self.boundary.push(Vec::new());
        }
        self.slot[id] as usize
    }

    /// Visits the partner lists as checkpoint state (streamed, not copied: a copy beside
    /// the lists was the coarse build-up's peak): the number of ids, then per id the rigid
    /// then the boundary list as a length and (partner, gf) pairs.
    pub fn visit(&self, visit: &mut dyn FnMut(StateValue)) {
        visit(StateValue::Integer(self.slot.len() as u32));
        for boundary in [false, true] {
            for id in 0..self.slot.len() {
                let list = if boundary {
                    self.boundary_of(id)
                } else {
                    self.rigid_of(id)
                };
                visit(StateValue::Integer(list.len() as u32));
                for c in list {
                    visit(StateValue::Integer(c.j));
                    visit(StateValue::Real(c.gf as f64));
                }
            }
        }
    }

    /// Reads what [`RigidContacts::visit`] visited, as saved, from `u[*ku..]` and `f[*kf..]`
    /// (gradient factors saved in double precision by earlier versions are rounded).
    pub fn load(u: &[u32], f: &[f64], ku: &mut usize, kf: &mut usize) -> Result<Self, String> {
        let mut next_u = || {
            let v = u
                .get(*ku)
                .copied()
                .ok_or("rigid contacts: integers end early");
            *ku += 1;
            v
        };
        let ids = next_u()? as usize;
        if ids > u.len() {
            return Err("rigid contacts: more ids than saved integers".into());
        }
        let mut out = Self::default();
        crate::buffer::resize_exact(&mut out.slot, ids, NO_SLOT);
        for boundary in [false, true] {
            for id in 0..ids {
                let len = next_u()? as usize;
                if len == 0 {
                    continue;
                }
                let mut list = Vec::with_capacity(len.min(u.len()));
                for _ in 0..len {
                    let j = next_u()?;
                    let gf = *f.get(*kf).ok_or("rigid contacts: reals end early")? as f32;
                    *kf += 1;
                    list.push(Contact { j, gf });
                }
                let s = out.slot_mut(id);
                if boundary {
                    out.boundary[s] = list;
                } else {
                    out.rigid[s] = list;
                }
            }
        }
        Ok(out)
    }

    /// Freezes every fluid particle below its material's solidus (`solidus[material]`,
    /// None: never) and records its static partners. Returns how many froze.
    pub fn rigidify(
        &mut self,
        p: &mut ParticleSet,
        nb: &Neighbours,
        solidus: &[Option<f64>],
    ) -> usize {
        let new: Vec<usize> = (0..p.live())
            .filter(|&i| {
                p.phase[i] == Phase::Fluid
                    && solidus
                        .get(p.material[i] as usize)
                        .copied()
                        .flatten()
                        .is_some_and(|ts| p.temperature[i] < ts)
            })
            .collect();
        for &i in &new {
            let id = p.id[i] as usize;
            let me_slot = self.slot_mut(id);
            let (js, gs) = nb.fluid.of(i);
            for (&j, &gf) in js.iter().zip(gs) {
                let j = j as usize;
                let jd = p.id[j] as usize;
                let gf = gf as f32;
                let (me, other) = (Contact { j: jd as u32, gf }, Contact { j: id as u32, gf });
                if p.phase[j] == Phase::Rigid {
                    // An old rigid partner lists only fluid neighbours: record both sides.
                    crate::buffer::push_growing_by(&mut self.rigid[me_slot], me, LIST_GROWTH);
                    let js = self.slot_mut(jd);
                    crate::buffer::push_growing_by(&mut self.rigid[js], other, LIST_GROWTH);
                } else if p.temperature[j] < solidus_of(p, solidus, j) {
                    // Freezing in this step too: its own list records the other side.
                    crate::buffer::push_growing_by(&mut self.rigid[me_slot], me, LIST_GROWTH);
                }
            }
            let (ks, gs) = nb.boundary.of(i);
            let list = &mut self.boundary[me_slot];
            list.reserve_exact(ks.len());
            list.extend(ks.iter().zip(gs).map(|(&k, &gf)| Contact {
                j: k,
                gf: gf as f32,
            }));
        }
        for &i in &new {
            p.phase[i] = Phase::Rigid;
            p.v[i] = crate::Vec3::zeros();
        }
        new.len()
    }
}

fn solidus_of(p: &ParticleSet, solidus: &[Option<f64>], j: usize) -> f64 {
    solidus
        .get(p.material[j] as usize)
        .copied()
        .flatten()
        .unwrap_or(f64::NEG_INFINITY)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_contact_takes_8_bytes_and_lists_round_trip() {
        assert_eq!(std::mem::size_of::<Contact>(), 8);
        let c = |j, gf| Contact { j, gf };
        let mut contacts = RigidContacts::default();
        for (id, rigid, boundary) in [
            (0, vec![c(1, -2.5e20)], vec![]),
            (1, vec![], vec![c(3, -0.5)]),
            (2, vec![c(0, 1.0), c(7, f32::MIN)], vec![]),
        ] {
            let s = contacts.slot_mut(id);
            contacts.rigid[s] = rigid;
            contacts.boundary[s] = boundary;
        }
        let mut state = crate::stage::StageState::default();
        contacts.visit(&mut |v| state.push(v));
        assert_eq!((state.u.len(), state.f.len()), (11, 4));
        let (mut ku, mut kf) = (0, 0);
        let back = RigidContacts::load(&state.u, &state.f, &mut ku, &mut kf).unwrap();
        assert_eq!((ku, kf), (state.u.len(), state.f.len()));
        for id in 0..4 {
            assert_eq!(back.rigid_of(id), contacts.rigid_of(id), "rigid of {id}");
            assert_eq!(
                back.boundary_of(id),
                contacts.boundary_of(id),
                "boundary of {id}"
            );
        }
        assert_eq!(back.rigid_of(2)[1].gf, f32::MIN);
        assert!(back.rigid_of(9).is_empty() && back.boundary_of(9).is_empty());
    }
}
