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
use crate::state::{ParticleSet, Phase};

/// Static partners of rigid particles, by particle id.
#[derive(Clone, Debug, Default)]
pub struct RigidContacts {
    /// Rigid partners (id, gf) of each rigid particle.
    pub rigid: Vec<Vec<(u32, f64)>>,
    /// Boundary partners (boundary index, gf) of each rigid particle.
    pub boundary: Vec<Vec<(u32, f64)>>,
}

impl RigidContacts {
    /// Appends the partner lists to `state` (checkpoints): per id, the rigid then the
    /// boundary list as a length and (partner, gf) pairs.
    pub fn save(&self, state: &mut crate::stage::StageState) {
        state.u.push(self.rigid.len() as u32);
        for lists in [&self.rigid, &self.boundary] {
            for list in lists {
                state.u.push(list.len() as u32);
                for &(j, gf) in list {
                    state.u.push(j);
                    state.f.push(gf);
                }
            }
        }
    }

    /// Reads what [`RigidContacts::save`] appended, from `u[*ku..]` and `f[*kf..]`.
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
                    list.push((j, gf));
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
        let new: Vec<usize> = (0..p.len())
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
                if p.phase[j] == Phase::Rigid {
                    // An old rigid partner lists only fluid neighbours: record both sides.
                    self.rigid[id].push((jd as u32, gf));
                    self.rigid[jd].push((id as u32, gf));
                } else if p.temperature[j] < solidus_of(p, solidus, j) {
                    // Freezing in this step too: its own list records the other side.
                    self.rigid[id].push((jd as u32, gf));
                }
            }
            let (ks, gs) = nb.boundary.of(i);
            self.boundary[id].extend(ks.iter().zip(gs).map(|(&k, &gf)| (k, gf)));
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
