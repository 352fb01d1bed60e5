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
/// factor (dW/dr)/r [m^-5]. Packed to 12 B (a (u32, f64) tuple pads to 16 B): the build-up
/// holds millions of them.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, packed(4))]
pub struct Contact {
    /// Partner id (rigid lists) or boundary index (boundary lists).
    pub j: u32,
    /// Gradient factor (dW/dr)/r [m^-5].
    pub gf: f64,
}

/// Static partners of rigid particles, by particle id.
#[derive(Clone, Debug, Default)]
pub struct RigidContacts {
    /// Rigid partners of each rigid particle.
    pub rigid: Vec<Vec<Contact>>,
    /// Boundary partners of each rigid particle.
    pub boundary: Vec<Vec<Contact>>,
}

/// A rigid list gains one entry per partner that freezes later: it grows by this many
/// entries at a time rather than doubling.
const LIST_GROWTH: usize = 8;

impl RigidContacts {
    /// Visits the partner lists as checkpoint state (streamed, not copied: a copy beside
    /// the lists was the coarse build-up's peak): the number of ids, then per id the rigid
    /// then the boundary list as a length and (partner, gf) pairs.
    pub fn visit(&self, visit: &mut dyn FnMut(StateValue)) {
        visit(StateValue::Integer(self.rigid.len() as u32));
        for lists in [&self.rigid, &self.boundary] {
            for list in lists {
                visit(StateValue::Integer(list.len() as u32));
                for c in list {
                    visit(StateValue::Integer(c.j));
                    visit(StateValue::Real(c.gf));
                }
            }
        }
    }

    /// Reads what [`RigidContacts::visit`] visited, as saved, from `u[*ku..]` and `f[*kf..]`.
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
        let mut out = Self::default();
        for side in 0..2 {
            let mut lists = Vec::with_capacity(ids.min(u.len()));
            for _ in 0..ids {
                let len = next_u()? as usize;
                let mut list = Vec::with_capacity(len.min(u.len()));
                for _ in 0..len {
                    let j = next_u()?;
                    let gf = *f.get(*kf).ok_or("rigid contacts: reals end early")?;
                    *kf += 1;
                    list.push(Contact { j, gf });
                }
                lists.push(list);
            }
            if side == 0 {
                out.rigid = lists;
            } else {
                out.boundary = lists;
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
        let ids = p.id.iter().copied().max().map_or(0, |m| m as usize + 1);
        if self.rigid.len() < ids {
            crate::buffer::resize_exact(&mut self.rigid, ids, Vec::new());
            crate::buffer::resize_exact(&mut self.boundary, ids, Vec::new());
        }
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
            let (js, gs) = nb.fluid.of(i);
            for (&j, &gf) in js.iter().zip(gs) {
                let j = j as usize;
                let jd = p.id[j] as usize;
                let (me, other) = (Contact { j: jd as u32, gf }, Contact { j: id as u32, gf });
                if p.phase[j] == Phase::Rigid {
                    // An old rigid partner lists only fluid neighbours: record both sides.
                    crate::buffer::push_growing_by(&mut self.rigid[id], me, LIST_GROWTH);
                    crate::buffer::push_growing_by(&mut self.rigid[jd], other, LIST_GROWTH);
                } else if p.temperature[j] < solidus_of(p, solidus, j) {
                    // Freezing in this step too: its own list records the other side.
                    crate::buffer::push_growing_by(&mut self.rigid[id], me, LIST_GROWTH);
                }
            }
            let (ks, gs) = nb.boundary.of(i);
            let list = &mut self.boundary[id];
            list.reserve_exact(ks.len());
            list.extend(ks.iter().zip(gs).map(|(&k, &gf)| Contact { j: k, gf }));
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
    fn a_contact_takes_12_bytes_and_lists_round_trip() {
        assert_eq!(std::mem::size_of::<Contact>(), 12);
        let c = |j, gf| Contact { j, gf };
        let contacts = RigidContacts {
            rigid: vec![vec![c(1, -2.5e20)], vec![], vec![c(0, 1.0), c(7, f64::MIN)]],
            boundary: vec![vec![], vec![c(3, -0.5)], vec![]],
        };
        let mut state = crate::stage::StageState::default();
        contacts.visit(&mut |v| state.push(v));
        assert_eq!((state.u.len(), state.f.len()), (11, 4));
        let (mut ku, mut kf) = (0, 0);
        let back = RigidContacts::load(&state.u, &state.f, &mut ku, &mut kf).unwrap();
        assert_eq!((ku, kf), (state.u.len(), state.f.len()));
        assert_eq!(
            (back.rigid, back.boundary),
            (contacts.rigid, contacts.boundary)
        );
    }
}
