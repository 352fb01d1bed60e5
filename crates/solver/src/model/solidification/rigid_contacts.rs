//! The static partners of rigid particles ([`super::rigidification_bobzin2023`]), kept in
//! one arena in the particles' order, and their checkpoint form.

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

/// Where one rigid particle's partners lie in the arena: `boundary` boundary partners from
/// `start`, then `rigid` rigid partners, then room for `cap - boundary - rigid` more.
#[derive(Clone, Copy, Debug)]
struct Span {
    start: usize,
    boundary: u32,
    rigid: u32,
    cap: u32,
}

impl Span {
    fn used(&self) -> usize {
        (self.boundary + self.rigid) as usize
    }
}

/// Static partners of rigid particles, by particle id, in one arena kept in the particles'
/// order: the conduction pass reads the lists of the rigid particles in index order, and
/// lists in separate allocations (in the order the particles froze) made every particle's
/// two lists two cache misses for their headers and two for their data (44 % of that pass
/// late in the coarse build-up). Only rigid particles hold lists (through `slot`): most ids
/// late in a build-up are escaped or still fluid.
#[derive(Clone, Debug, Default)]
pub struct RigidContacts {
    /// Per particle id: its place in `span` (u32::MAX: none yet).
    slot: Vec<u32>,
    /// Per slot: its lists in `arena`.
    span: Vec<Span>,
    /// Every list, with room after each to grow.
    arena: Vec<Contact>,
    /// Whether the slots and the arena follow the rigid particles' order ([`Self::rigidify`]
    /// restores it when the arena fills, and after a restore).
    pub(super) ordered: bool,
    /// Reused by [`Self::rigidify`]: the freezing particles, and one's rigid and wall
    /// partners.
    pub(super) new: Vec<usize>,
    pub(super) mine: Vec<Contact>,
    pub(super) boundary: Vec<Contact>,
}

/// A rigid list gains one entry per partner that freezes later: a full list moves to the
/// arena's end with room for this many more (the room it left is reclaimed by the next
/// compaction).
pub(super) const LIST_GROWTH: usize = 8;

/// A compaction leaves this fraction of the lists' entries as headroom at the arena's end
/// (new and moved lists go there; the next compaction runs when it is used up).
const HEADROOM: usize = 8;

const NO_SLOT: u32 = u32::MAX;

const EMPTY: Contact = Contact { j: 0, gf: 0.0 };

impl RigidContacts {
    /// Bytes held (lists and reused buffers).
    pub fn heap_bytes(&self) -> usize {
        use crate::buffer::bytes;
        bytes(&self.slot)
            + bytes(&self.span)
            + bytes(&self.arena)
            + bytes(&self.new)
            + bytes(&self.mine)
            + bytes(&self.boundary)
    }

    /// The rigid partners of particle `id` (empty if it is not rigid).
    #[inline]
    pub fn rigid_of(&self, id: usize) -> &[Contact] {
        self.span_of(id).map_or(&[], |s| {
            let b = s.start + s.boundary as usize;
            &self.arena[b..b + s.rigid as usize]
        })
    }

    /// The boundary partners of particle `id` (empty if it is not rigid).
    #[inline]
    pub fn boundary_of(&self, id: usize) -> &[Contact] {
        self.span_of(id)
            .map_or(&[], |s| &self.arena[s.start..s.start + s.boundary as usize])
    }

    #[inline]
    fn span_of(&self, id: usize) -> Option<&Span> {
        match self.slot.get(id) {
            Some(&s) if s != NO_SLOT => Some(&self.span[s as usize]),
            _ => None,
        }
    }

    /// Places lists (`boundary`, then `rigid`) for `id` at the arena's end, with room to
    /// grow; any lists it had are left behind.
    pub(super) fn place(&mut self, id: usize, boundary: &[Contact], rigid: &[Contact]) {
        if self.slot.len() <= id {
            // Amortised growth: ids freeze in no order, and exact growth reallocated the
            // map at every new highest id.
            self.slot.resize(id + 1, NO_SLOT);
        }
        let span = Span {
            start: self.arena.len(),
            boundary: boundary.len() as u32,
            rigid: rigid.len() as u32,
            cap: (boundary.len() + rigid.len() + LIST_GROWTH) as u32,
        };
        self.arena.extend_from_slice(boundary);
        self.arena.extend_from_slice(rigid);
        self.arena.resize(span.start + span.cap as usize, EMPTY);
        match self.slot[id] {
            NO_SLOT => {
                self.slot[id] = self.span.len() as u32;
                self.span.push(span);
            }
            s => self.span[s as usize] = span,
        }
    }

    /// Appends a rigid partner to the lists of `id` (opened if it has none); a full list
    /// moves to the arena's end.
    pub(super) fn push_rigid(&mut self, id: usize, c: Contact) {
        let Some(&s) = self.slot.get(id).filter(|&&s| s != NO_SLOT) else {
            return self.place(id, &[], &[c]);
        };
        let s = s as usize;
        let span = self.span[s];
        if span.used() == span.cap as usize {
            let (start, used) = (span.start, span.used());
            self.arena.extend_from_within(start..start + used);
            self.arena.resize(self.arena.len() + LIST_GROWTH, EMPTY);
            self.span[s].start = self.arena.len() - used - LIST_GROWTH;
            self.span[s].cap = (used + LIST_GROWTH) as u32;
        }
        let span = &mut self.span[s];
        self.arena[span.start + span.used()] = c;
        span.rigid += 1;
    }

    /// Entries a push to the lists of `id` may append at most (a move with its room).
    pub(super) fn push_need(&self, id: usize) -> usize {
        self.span_of(id).map_or(0, Span::used) + LIST_GROWTH + 1
    }

    /// Compacts (in the order of the rigid particles of `p`) unless `extra` more entries
    /// fit in the arena's capacity: the arena never reallocates otherwise, so it holds at
    /// most the lists, their room, and the headroom.
    pub(super) fn make_room(&mut self, extra: usize, p: &ParticleSet) {
        if self.arena.len() + extra > self.arena.capacity() {
            self.compact_in_order(p, extra);
        }
    }

    pub(super) fn compact_in_order(&mut self, p: &ParticleSet, extra: usize) {
        let rigid = (0..p.live()).filter(|&i| p.phase[i] == Phase::Rigid);
        self.compact(rigid.map(|i| p.id[i] as usize), extra);
    }

    /// Rebuilds the arena and the slots in the order of the particle ids `order` (slots no
    /// id of it names follow in their old order), each list with room for its next few
    /// partners, and after them headroom for `extra` entries at least.
    fn compact(&mut self, order: impl Iterator<Item = usize>, extra: usize) {
        let mut sequence = Vec::with_capacity(self.span.len());
        let mut taken = vec![false; self.span.len()];
        for id in order {
            if let Some(&s) = self.slot.get(id).filter(|&&s| s != NO_SLOT)
                && !std::mem::replace(&mut taken[s as usize], true)
            {
                sequence.push(s);
            }
        }
        sequence.extend((0..self.span.len() as u32).filter(|&s| !taken[s as usize]));
        let room = |sp: &Span| (sp.used() + 1).next_multiple_of(LIST_GROWTH);
        let total: usize = self.span.iter().map(room).sum();
        let mut arena = Vec::with_capacity(total + (total / HEADROOM).max(extra) + LIST_GROWTH);
        let mut renumber = vec![NO_SLOT; self.span.len()];
        let mut span = Vec::with_capacity(self.span.len());
        for &s in &sequence {
            let old = self.span[s as usize];
            let cap = room(&old);
            renumber[s as usize] = span.len() as u32;
            span.push(Span {
                start: arena.len(),
                cap: cap as u32,
                ..old
            });
            arena.extend_from_slice(&self.arena[old.start..old.start + old.used()]);
            arena.resize(arena.len() + cap - old.used(), EMPTY);
        }
        for s in self.slot.iter_mut().filter(|s| **s != NO_SLOT) {
            *s = renumber[*s as usize];
        }
        (self.arena, self.span, self.ordered) = (arena, span, true);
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
    /// (gradient factors saved in double precision by earlier versions are rounded): the
    /// lengths first, so that the arena is sized once, then the lists.
    pub fn load(u: &[u32], f: &[f64], ku: &mut usize, kf: &mut usize) -> Result<Self, String> {
        let ids = *u.get(*ku).ok_or("rigid contacts: integers end early")? as usize;
        if ids > u.len() {
            return Err("rigid contacts: more ids than saved integers".into());
        }
        // Pass 1: the lengths, [rigid, boundary] per id.
        let mut len = vec![[0u32; 2]; ids];
        let (mut k, mut reals) = (*ku + 1, 0usize);
        for part in 0..2 {
            for l in len.iter_mut() {
                let n = *u.get(k).ok_or("rigid contacts: integers end early")?;
                k += 1 + n as usize;
                reals += n as usize;
                l[part] = n;
            }
        }
        if k > u.len() {
            return Err("rigid contacts: integers end early".into());
        }
        if *kf + reals > f.len() {
            return Err("rigid contacts: reals end early".into());
        }
        // Pass 2: the lists, in id order.
        let mut out = Self::default();
        crate::buffer::resize_exact(&mut out.slot, ids, NO_SLOT);
        let mut total = 0;
        for (id, l) in len.iter().enumerate() {
            if l[0] + l[1] > 0 {
                out.slot[id] = out.span.len() as u32;
                let used = (l[0] + l[1]) as usize;
                out.span.push(Span {
                    start: total,
                    boundary: l[1],
                    rigid: l[0],
                    cap: used as u32,
                });
                total += used;
            }
        }
        out.arena = vec![EMPTY; total];
        let (mut k, mut kr) = (*ku + 1, *kf);
        for part in 0..2 {
            for (id, l) in len.iter().enumerate() {
                k += 1;
                let s = out.slot[id];
                if s == NO_SLOT {
                    continue;
                }
                let sp = out.span[s as usize];
                let at = if part == 0 {
                    sp.start + sp.boundary as usize
                } else {
                    sp.start
                };
                for e in 0..l[part] as usize {
                    out.arena[at + e] = Contact {
                        j: u[k + e],
                        gf: f[kr + e] as f32,
                    };
                }
                k += l[part] as usize;
                kr += l[part] as usize;
            }
        }
        (*ku, *kf) = (k, kr);
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn a_contact_takes_8_bytes_and_lists_round_trip() {
        assert_eq!(std::mem::size_of::<Contact>(), 8);
        let c = |j, gf| Contact { j, gf };
        let mut contacts = RigidContacts::default();
        contacts.place(0, &[], &[c(1, -2.5e20)]);
        contacts.place(1, &[c(3, -0.5)], &[]);
        contacts.place(2, &[], &[c(0, 1.0), c(7, f32::MIN)]);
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
        for cut in 0..state.u.len() {
            let (mut ku, mut kf) = (0, 0);
            assert!(
                RigidContacts::load(&state.u[..cut], &state.f, &mut ku, &mut kf).is_err(),
                "integers cut at {cut}"
            );
        }
        let (mut ku, mut kf) = (0, 0);
        assert!(RigidContacts::load(&state.u, &state.f[..3], &mut ku, &mut kf).is_err());
    }

    #[derive(Clone, Debug)]
    enum Op {
        /// Lists placed for id (a new one, or replacing its lists).
        Place(usize, Vec<u32>, Vec<u32>),
        /// A rigid partner appended to id's list.
        Push(usize, u32),
        /// Compaction in a shuffled id order (seeded), with that much headroom asked.
        Compact(u64, usize),
    }

    fn ops() -> impl Strategy<Value = Vec<Op>> {
        let ids = 0..40usize;
        let list = || proptest::collection::vec(0..1000u32, 0..12);
        let op = prop_oneof![
            1 => (ids.clone(), list(), list()).prop_map(|(i, b, r)| Op::Place(i, b, r)),
            3 => (ids, 0..1000u32).prop_map(|(i, j)| Op::Push(i, j)),
            1 => (any::<u64>(), 0..50usize).prop_map(|(s, e)| Op::Compact(s, e)),
        ];
        proptest::collection::vec(op, 1..200)
    }

    proptest! {
        /// Lists kept in the arena read back as separate lists would, through moves that
        /// grow them and compactions in any order, and a checkpoint round trip; the
        /// arena's capacity stays within its lists, their room and the headroom.
        #[test]
        fn arena_lists_are_separate_lists(ops in ops()) {
            let c = |j: u32| Contact { j, gf: -(j as f32) - 0.5 };
            let mut model: Vec<(Vec<Contact>, Vec<Contact>)> = vec![(vec![], vec![]); 40];
            let mut a = RigidContacts::default();
            for op in ops {
                match op {
                    Op::Place(id, b, r) => {
                        let (b, r): (Vec<_>, Vec<_>) =
                            (b.into_iter().map(c).collect(), r.into_iter().map(c).collect());
                        a.place(id, &b, &r);
                        model[id] = (b, r);
                    }
                    Op::Push(id, j) => {
                        a.push_rigid(id, c(j));
                        model[id].1.push(c(j));
                    }
                    Op::Compact(seed, extra) => {
                        let mut order: Vec<usize> = (0..45).collect();
                        let mut rng = crate::rng::SplitMix64(seed);
                        for k in (1..order.len()).rev() {
                            order.swap(k, (rng.next_u64() % (k as u64 + 1)) as usize);
                        }
                        a.compact(order.into_iter().take(30), extra);
                        let used: usize = a.span.iter().map(|s| s.cap as usize).sum();
                        prop_assert!(a.arena.capacity() - a.arena.len() >= extra);
                        prop_assert!(used <= a.span.iter().map(|s| s.used() + LIST_GROWTH).sum::<usize>());
                        prop_assert!(a.arena.capacity() <= used + (used / HEADROOM).max(extra) + LIST_GROWTH);
                    }
                }
                for (id, (b, r)) in model.iter().enumerate() {
                    prop_assert_eq!(a.boundary_of(id), &b[..], "boundary of {}", id);
                    prop_assert_eq!(a.rigid_of(id), &r[..], "rigid of {}", id);
                }
            }
            let mut state = crate::stage::StageState::default();
            a.visit(&mut |v| state.push(v));
            let (mut ku, mut kf) = (0, 0);
            let back = RigidContacts::load(&state.u, &state.f, &mut ku, &mut kf).unwrap();
            for (id, (b, r)) in model.iter().enumerate() {
                prop_assert_eq!(back.boundary_of(id), &b[..]);
                prop_assert_eq!(back.rigid_of(id), &r[..]);
            }
        }
    }
}
