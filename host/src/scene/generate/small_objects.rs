//! Stage 5, *small objects*: first the receptacles that stay empty
//! (`house.empty_receptacles`), then several per small class, each on one of the
//! other receptacles drawn by affinity weight, on its top face, not overlapping what else is there and within
//! reach of a free cell.

use std::collections::HashMap;

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::furniture::{solid_of, MIN_GAP};
use super::numbers::{draw_size, normalize_deg, rotate, round_to, uniform};
use super::Gen;
use crate::scene::classes::{ClassId, Group};
use crate::scene::house::{House, Object};
use crate::scene::solids::{Solid, Solids};
use crate::scene::traversability::Traversability;
use crate::scene::validate::{
    footprint_within, nearest_reachable, overlap_depth, z_overlap, REACH_DISTANCE, TOUCH_TOLERANCE,
};

/// Candidate placements tried per small object.
const SMALL_TRIES: usize = 80;

/// The furnished house as small objects see it: its solids and free space, and the
/// solids of everything placed so far (furniture first, in object order, so a
/// receptacle's object index is also its index here).
struct Surfaces {
    solids: Solids,
    trav: Traversability,
    labels: Vec<u32>,
    placed: Vec<Solid>,
}

/// Every receptacle instance a small class may stand on, with its class's affinity
/// weight, and the weights' sum.
struct Receptacles {
    list: Vec<(usize, f64)>,
    total: f64,
}

impl Receptacles {
    /// An object index drawn by weight.
    fn draw(&self, rng: &mut ChaCha8Rng) -> usize {
        let mut x = rng.random_range(0.0..self.total);
        let &(ri, _) = self
            .list
            .iter()
            .find(|r| {
                x -= r.1;
                x < 0.0
            })
            .unwrap_or(self.list.last().expect("not empty"));
        ri
    }
}

/// The receptacles `house.empty_receptacles` keeps empty: a flag per object, how
/// many are set, and how many receptacles they were drawn from.
struct Empty {
    of: Vec<bool>,
    count: usize,
    total: usize,
}

impl Gen<'_> {
    /// Places `small_per_class` instances of every small class, scarcest first, and
    /// names them on from `counters`.
    pub(super) fn place_small(
        &self,
        rng: &mut ChaCha8Rng,
        house: &mut House,
        counters: &mut HashMap<String, usize>,
    ) -> Result<(), String> {
        // Small objects stand inside their receptacle's footprint, whose blocked
        // cells already cover theirs, so the grid of the furnished house stays right.
        let solids = Solids::build(house, self.classes);
        let trav = Traversability::build(house, &solids);
        let (labels, _) = trav.components();
        let placed: Vec<Solid> = solids
            .solids
            .iter()
            .filter(|s| !s.is_structure())
            .copied()
            .collect();
        let mut surfaces = Surfaces {
            solids,
            trav,
            labels,
            placed,
        };
        let furniture = house.objects.len();
        let empty = self.draw_empty(rng, house);
        let [lo, hi] = self.cfg.house.small_per_class;
        let frac = self.cfg.house.empty_receptacles;
        let emptied = |n: usize| {
            if empty.count == 0 {
                String::new()
            } else {
                format!(
                    "; `house.empty_receptacles` = {frac} left {} of the house's {} receptacles empty, {n} of them this class's",
                    empty.count, empty.total
                )
            }
        };
        for small in self.scarcest_first(house, &empty.of) {
            let def = self.classes.get(small);
            let recs = self.receptacles(house, furniture, small, &empty.of);
            if recs.list.is_empty() {
                let gone = self.receptacles(house, furniture, small, &[]).list.len();
                return Err(format!(
                    "no receptacle for `{}` in the house{}",
                    def.name,
                    emptied(gone)
                ));
            }
            let n = rng.random_range(lo..=hi);
            for placed in 0..n {
                let found = (0..SMALL_TRIES)
                    .find_map(|_| self.propose_small(rng, house, small, &recs, &surfaces));
                let Some((obj, s)) = found else {
                    let gone =
                        self.receptacles(house, furniture, small, &[]).list.len() - recs.list.len();
                    return Err(format!(
                        "no receptacle had room for another `{}` ({placed} of the {n} drawn from `house.small_per_class` = {:?} placed on its {} receptacles{})",
                        def.name,
                        self.cfg.house.small_per_class,
                        recs.list.len(),
                        emptied(gone)
                    ));
                };
                let k = counters.entry(def.name.clone()).or_default();
                let obj = Object {
                    id: format!("{}_{k}", def.name),
                    ..obj
                };
                *k += 1;
                house.objects.push(obj);
                surfaces.placed.push(s);
            }
        }
        Ok(())
    }

    /// The small classes, scarcest first: the class whose receptacles offer the
    /// least top area (fry pans: stoves and counters) chooses before the others fill
    /// those tops.
    fn scarcest_first(&self, house: &House, empty: &[bool]) -> Vec<ClassId> {
        let top_area = |small: ClassId| -> f64 {
            let recs = self.affinity.receptacles(small);
            house
                .objects
                .iter()
                .enumerate()
                .filter(|&(i, _)| !empty.get(i).copied().unwrap_or(false))
                .map(|(_, o)| o)
                .filter(|o| recs.iter().any(|&(r, _)| self.classes.name(r) == o.class))
                .map(|o| o.size[0] * o.size[1])
                .sum()
        };
        let mut order: Vec<(f64, ClassId)> = self
            .classes
            .in_group(Group::Small)
            .map(|c| (top_area(c), c))
            .collect();
        order.sort_by(|a, b| a.0.total_cmp(&b.0));
        order.into_iter().map(|(_, c)| c).collect()
    }

    /// `house.empty_receptacles` of the house's receptacles, drawn uniformly without
    /// replacement: the instances among the furniture of a class some small class
    /// stands on (by the affinity table), `floor(fraction × their number)` of them.
    /// Draws nothing when the fraction is 0, so houses of settings without empty
    /// receptacles come out as before the setting existed.
    fn draw_empty(&self, rng: &mut ChaCha8Rng, house: &House) -> Empty {
        let mut of = vec![false; house.objects.len()];
        let frac = self.cfg.house.empty_receptacles;
        if frac <= 0.0 {
            return Empty {
                of,
                count: 0,
                total: 0,
            };
        }
        let hosts: Vec<ClassId> = self
            .classes
            .in_group(Group::Small)
            .flat_map(|s| self.affinity.receptacles(s).iter().map(|&(r, _)| r))
            .collect();
        let mut candidates: Vec<usize> = (0..house.objects.len())
            .filter(|&i| {
                self.classes
                    .id(&house.objects[i].class)
                    .is_some_and(|c| hosts.contains(&c))
            })
            .collect();
        let total = candidates.len();
        // Below 1, so at least one receptacle always stays.
        let count = (frac * total as f64).floor() as usize;
        // A partial Fisher–Yates shuffle: the first `count` are the empty ones.
        for k in 0..count {
            let j = rng.random_range(k..total);
            candidates.swap(k, j);
            of[candidates[k]] = true;
        }
        Empty { of, count, total }
    }

    /// Every receptacle instance among the first `furniture` objects for `small`,
    /// except those `empty` marks.
    fn receptacles(
        &self,
        house: &House,
        furniture: usize,
        small: ClassId,
        empty: &[bool],
    ) -> Receptacles {
        let weights: HashMap<ClassId, f64> =
            self.affinity.receptacles(small).iter().copied().collect();
        let list: Vec<(usize, f64)> = (0..furniture)
            .filter(|&i| !empty.get(i).copied().unwrap_or(false))
            .filter_map(|i| {
                let c = self.classes.id(&house.objects[i].class)?;
                weights.get(&c).map(|&w| (i, w))
            })
            .collect();
        let total = list.iter().map(|r| r.1).sum();
        Receptacles { list, total }
    }

    /// One candidate: a receptacle by weight, a size and turn, a spot on its top; the
    /// object (without its id yet) and its solid if it is clear of what is there and
    /// within reach.
    fn propose_small(
        &self,
        rng: &mut ChaCha8Rng,
        house: &House,
        small: ClassId,
        recs: &Receptacles,
        surfaces: &Surfaces,
    ) -> Option<(Object, Solid)> {
        let def = self.classes.get(small);
        let ri = recs.draw(rng);
        let rec = &house.objects[ri];
        let rs = &surfaces.placed[ri];
        let size = draw_size(rng, def);
        let turn = 90.0 * rng.random_range(0..4) as f64 + uniform(rng, [-20.0, 20.0]);
        let (sn, cs) = turn.to_radians().sin_cos();
        let ex = (cs.abs() * size[0] + sn.abs() * size[1]) / 2.0;
        let ey = (sn.abs() * size[0] + cs.abs() * size[1]) / 2.0;
        let (mx, my) = (rs.half[0] - ex - 0.01, rs.half[1] - ey - 0.01);
        if mx < 0.0 || my < 0.0 {
            return None;
        }
        let l = [uniform(rng, [-mx, mx]), uniform(rng, [-my, my])];
        let w = rotate(l, rec.rotation);
        let obj = Object {
            id: String::new(),
            class: def.name.clone(),
            size,
            position: [
                round_to(rec.position[0] + w[0], 0.001),
                round_to(rec.position[1] + w[1], 0.001),
                round_to(rec.position[2] + rec.size[2], 0.001),
            ],
            rotation: normalize_deg(rec.rotation + turn),
            on: Some(rec.id.clone()),
        };
        let s = solid_of(&obj, small, house.objects.len());
        let clear = footprint_within(&s, rs, 0.0)
            && surfaces.placed.iter().enumerate().all(|(i, p)| {
                i == ri || z_overlap(&s, p) <= TOUCH_TOLERANCE || overlap_depth(&s, p) <= -MIN_GAP
            });
        let reachable = || {
            nearest_reachable(
                &surfaces.trav,
                &surfaces.labels,
                &surfaces.solids,
                &s,
                REACH_DISTANCE,
            )
            .is_some()
        };
        (clear && reachable()).then_some((obj, s))
    }
}
