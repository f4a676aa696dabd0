//! Stage 1, *plan*: which rooms the house has, how large each should be, and where
//! each goes. Rooms are laid out in three bands — public rooms, a full-width hallway,
//! private rooms — each band a row of columns of one room or two stacked small
//! rooms, on a 5 cm lattice in integer centimetres so shared edges compare exactly.

use std::collections::{BTreeMap, HashMap};

use rand::seq::{IndexedRandom, SliceRandom};
use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::config::Zone;
use super::numbers::{cm, lattice, uniform};
use super::Gen;
use crate::scene::house::RoomKind;

/// Hard limits on a band's depth, whatever the areas say.
const BAND_DEPTH_LIMITS: [f64; 2] = [2.8, 6.6];

pub(super) struct PlanRoom {
    pub(super) id: String,
    pub(super) kind: RoomKind,
    /// [x0, y0, x1, y1] in centimetres.
    pub(super) rect: [i64; 4],
}

impl PlanRoom {
    pub(super) fn outline(&self) -> Vec<[f64; 2]> {
        let [x0, y0, x1, y1] = self.rect.map(cm);
        vec![[x0, y0], [x1, y0], [x1, y1], [x0, y1]]
    }
}

/// A room to be laid out, with its target area.
#[derive(Clone, Copy)]
struct Want {
    kind: RoomKind,
    area: f64,
}

/// The two bands' columns, each column's width, each band's depth (metres) and the
/// house's width: what the lattice layout is drawn from.
struct Shape {
    cols: [Vec<Vec<Want>>; 2],
    widths: [Vec<f64>; 2],
    depths: [f64; 2],
    house_w: f64,
}

/// The lattice lines (cm) of the layout: band 0 at the bottom, then the hallway from
/// `y_hall0` to `y_hall1`, then band 1 up to `y_top`; the house spans x = 0..`x_end`.
struct Lines {
    y_hall0: i64,
    y_hall1: i64,
    y_top: i64,
    x_end: i64,
}

impl Gen<'_> {
    /// Room types and counts, target areas, bands, columns, and the lattice layout.
    ///
    /// The steps draw from `rng` in a fixed order; a house file records only its
    /// seed, so reordering them would change every generated house.
    pub(super) fn plan_rooms(&self, rng: &mut ChaCha8Rng) -> Result<Vec<PlanRoom>, String> {
        let hp = &self.cfg.house;
        let counts = self.draw_room_counts(rng);
        let (halls, public, mut private) = self.draw_targets(rng, &counts);
        let public = self.chain_public(rng, public);
        private.shuffle(rng);
        let bands = self.balance_bands(rng, public, private);
        // Coin flips for stacking, drawn up front so that the shape loop below is a
        // pure function of them.
        let coins = bands.clone().map(|b| {
            (0..b.len() / 2)
                .map(|_| {
                    (
                        rng.random_bool(self.cfg.house.stack_prob),
                        rng.random_bool(0.5),
                    )
                })
                .collect::<Vec<_>>()
        });
        let hall_w = uniform(rng, hp.hallway_width);
        let mean_depth = uniform(rng, hp.band_depth);
        let shape = self.fit_shape(&bands, &coins, hall_w, mean_depth);
        let lines = Lines::of(&shape, hall_w);
        let mut rooms = self.lay_out_bands(&shape, &lines)?;
        lay_out_hallways(rng, &halls, &lines, &mut rooms);
        self.name_rooms(rooms)
    }

    /// How many rooms of each type: every type's minimum, then random types that are
    /// below their maximum until the drawn total is reached.
    fn draw_room_counts(&self, rng: &mut ChaCha8Rng) -> BTreeMap<RoomKind, usize> {
        let hp = &self.cfg.house;
        let n = rng.random_range(hp.rooms[0]..=hp.rooms[1]);
        let mut counts: BTreeMap<RoomKind, usize> = self
            .cfg
            .rooms
            .iter()
            .map(|(k, s)| (*k, s.count[0]))
            .collect();
        let mut total: usize = counts.values().sum();
        while total < n {
            let open: Vec<RoomKind> = self
                .cfg
                .rooms
                .iter()
                .filter(|(k, s)| counts[k] < s.count[1])
                .map(|(k, _)| *k)
                .collect();
            let Some(&k) = open.choose(rng) else { break };
            *counts
                .get_mut(&k)
                .expect("every configured kind is counted") += 1;
            total += 1;
        }
        counts
    }

    /// Each room's target area, sorted by zone: (hallways, public, private).
    /// Hallways have no target; their size follows from the bands.
    fn draw_targets(
        &self,
        rng: &mut ChaCha8Rng,
        counts: &BTreeMap<RoomKind, usize>,
    ) -> (Vec<RoomKind>, Vec<Want>, Vec<Want>) {
        let mut halls = Vec::new();
        let mut public = Vec::new();
        let mut private = Vec::new();
        for (&kind, &c) in counts {
            let spec = self.cfg.spec(kind);
            for _ in 0..c {
                match spec.zone {
                    Zone::Hall => halls.push(kind),
                    zone => {
                        let area = uniform(rng, spec.area.expect("checked at load"));
                        let w = Want { kind, area };
                        if zone == Zone::Public {
                            public.push(w)
                        } else {
                            private.push(w)
                        }
                    }
                }
            }
        }
        (halls, public, private)
    }

    /// Public rooms in a chain so that open-plan pairs are neighbours: start from the
    /// one with the fewest open-plan partners, always continue with a partner; then a
    /// coin for the chain's direction.
    fn chain_public(&self, rng: &mut ChaCha8Rng, mut public: Vec<Want>) -> Vec<Want> {
        let mut chain: Vec<Want> = Vec::new();
        let partners = |w: &Want, rest: &[Want]| {
            rest.iter()
                .filter(|o| self.cfg.is_open_pair(w.kind, o.kind))
                .count()
        };
        while !public.is_empty() {
            let pick = match chain.last() {
                Some(last) => public
                    .iter()
                    .position(|w| self.cfg.is_open_pair(last.kind, w.kind)),
                None => None,
            }
            .unwrap_or_else(|| {
                (0..public.len())
                    .min_by_key(|&i| partners(&public[i], &public))
                    .expect("not empty")
            });
            chain.push(public.remove(pick));
        }
        if rng.random_bool(0.5) {
            chain.reverse();
        }
        chain
    }

    /// Balances the bands: moves private rooms to an end of the public band while
    /// that brings the two areas closer; then a coin for which band is at the bottom.
    fn balance_bands(
        &self,
        rng: &mut ChaCha8Rng,
        mut public: Vec<Want>,
        mut private: Vec<Want>,
    ) -> [Vec<Want>; 2] {
        let sum = |v: &[Want]| v.iter().map(|w| w.area).sum::<f64>();
        loop {
            let diff = sum(&private) - sum(&public);
            let best = (0..private.len())
                .filter(|&i| (diff - 2.0 * private[i].area).abs() < diff.abs() - 1.0)
                .min_by(|&a, &b| {
                    (diff / 2.0 - private[a].area)
                        .abs()
                        .total_cmp(&(diff / 2.0 - private[b].area).abs())
                });
            let Some(i) = best else { break };
            let w = private.remove(i);
            if rng.random_bool(0.5) {
                public.insert(0, w)
            } else {
                public.push(w)
            }
        }
        let mut bands = [public, private];
        if rng.random_bool(0.5) {
            bands.swap(0, 1);
        }
        bands
    }

    /// Widths and depths in metres; scales the target areas when the house would come
    /// out too small or too large (a few rounds, until within 0.5 m² of the target).
    fn fit_shape(
        &self,
        bands: &[Vec<Want>; 2],
        coins: &[Vec<(bool, bool)>; 2],
        hall_w: f64,
        mean_depth: f64,
    ) -> Shape {
        let hp = &self.cfg.house;
        let mut scale = 1.0;
        let mut shape = None;
        for _ in 0..4 {
            let band_area = bands
                .clone()
                .map(|b| b.iter().map(|w| w.area * scale).sum::<f64>());
            let width = (band_area[0] + band_area[1]) / (2.0 * mean_depth);
            let depths =
                band_area.map(|a| (a / width).clamp(BAND_DEPTH_LIMITS[0], BAND_DEPTH_LIMITS[1]));
            let cols = [0, 1].map(|b| self.columns(&bands[b], depths[b], &coins[b]));
            let mut widths: [Vec<f64>; 2] = [0, 1].map(|b| {
                cols[b]
                    .iter()
                    .map(|col| {
                        let area: f64 = col.iter().map(|w| w.area * scale).sum();
                        let min = col
                            .iter()
                            .map(|w| self.cfg.spec(w.kind).min_side)
                            .fold(0.0, f64::max);
                        (area / depths[b]).max(min)
                    })
                    .collect()
            });
            let house_w = widths
                .iter()
                .map(|w| w.iter().sum::<f64>())
                .fold(0.0, f64::max);
            for w in widths.iter_mut() {
                let s = house_w / w.iter().sum::<f64>();
                w.iter_mut().for_each(|x| *x *= s);
            }
            let house_area = house_w * (depths[0] + depths[1] + hall_w);
            let [lo, hi] = hp.area;
            let target = house_area.clamp(lo + 0.15 * (hi - lo), hi - 0.15 * (hi - lo));
            shape = Some(Shape {
                cols,
                widths,
                depths,
                house_w,
            });
            if (house_area - target).abs() < 0.5 {
                break;
            }
            scale *= target / house_area;
        }
        shape.expect("the loop runs")
    }

    /// Groups a band's rooms into columns: for each coin that says so, the first two
    /// single stackable rooms whose `min_side`s fit one behind the other in `depth`
    /// share a column (in the order the coin's second half says).
    fn columns(&self, band: &[Want], depth: f64, coins: &[(bool, bool)]) -> Vec<Vec<Want>> {
        let mut cols: Vec<Vec<Want>> = band.iter().map(|&w| vec![w]).collect();
        let min = |w: &Want| self.cfg.spec(w.kind).min_side;
        for &(stack, swap) in coins {
            if !stack {
                continue;
            }
            let single: Vec<usize> = (0..cols.len())
                .filter(|&c| cols[c].len() == 1 && self.cfg.spec(cols[c][0].kind).stackable)
                .collect();
            let pair = single.iter().enumerate().find_map(|(n, &a)| {
                single[n + 1..]
                    .iter()
                    .find(|&&b| min(&cols[a][0]) + min(&cols[b][0]) + 0.2 <= depth)
                    .map(|&b| (a, b))
            });
            let Some((a, b)) = pair else { break };
            let moved = cols.remove(b);
            cols[a].extend(moved);
            if swap {
                cols[a].reverse();
            }
        }
        cols
    }

    /// The band rooms' lattice rectangles, column by column; in a stacked column the
    /// inner room touches the hallway and the depth is shared by target area.
    fn lay_out_bands(
        &self,
        shape: &Shape,
        lines: &Lines,
    ) -> Result<Vec<(RoomKind, [i64; 4])>, String> {
        let mut rooms: Vec<(RoomKind, [i64; 4])> = Vec::new();
        for b in 0..2 {
            let mut x = 0.0;
            let (y_out, y_in) = if b == 0 {
                (0, lines.y_hall0)
            } else {
                (lines.y_top, lines.y_hall1)
            };
            for (c, col) in shape.cols[b].iter().enumerate() {
                let x0 = lattice(x);
                x += shape.widths[b][c];
                let x1 = if c + 1 == shape.cols[b].len() {
                    lines.x_end
                } else {
                    lattice(x)
                };
                let span = |ya: i64, yb: i64| [x0, ya.min(yb), x1, ya.max(yb)];
                match col.as_slice() {
                    [one] => rooms.push((one.kind, span(y_out, y_in))),
                    [inner, outer] => {
                        // The inner room touches the hallway.
                        let depth = cm((y_in - y_out).abs());
                        let share = depth * inner.area / (inner.area + outer.area);
                        let (lo, hi) = (
                            self.cfg.spec(inner.kind).min_side,
                            depth - self.cfg.spec(outer.kind).min_side,
                        );
                        if lo > hi {
                            return Err(format!(
                                "a {depth:.2} m band is too shallow to stack {} and {}",
                                inner.kind.name(),
                                outer.kind.name()
                            ));
                        }
                        let d_in = lattice(share.clamp(lo, hi));
                        let y_mid = if b == 0 { y_in - d_in } else { y_in + d_in };
                        rooms.push((inner.kind, span(y_mid, y_in)));
                        rooms.push((outer.kind, span(y_out, y_mid)));
                    }
                    _ => unreachable!("columns hold one or two rooms"),
                }
            }
        }
        Ok(rooms)
    }

    /// Numbers the rooms per type (`bedroom_0`, `bedroom_1`, …) and refuses a room
    /// that came out below its type's `min_side`.
    fn name_rooms(&self, rooms: Vec<(RoomKind, [i64; 4])>) -> Result<Vec<PlanRoom>, String> {
        let mut per_kind: HashMap<RoomKind, usize> = HashMap::new();
        let mut out = Vec::new();
        for (kind, rect) in rooms {
            let k = per_kind.entry(kind).or_default();
            let (w, d) = (cm(rect[2] - rect[0]), cm(rect[3] - rect[1]));
            let min = self.cfg.spec(kind).min_side;
            if w.min(d) < min - 0.05 {
                return Err(format!(
                    "{}_{k} came out {w:.2} m × {d:.2} m, below its min_side {min}",
                    kind.name()
                ));
            }
            out.push(PlanRoom {
                id: format!("{}_{k}", kind.name()),
                kind,
                rect,
            });
            *k += 1;
        }
        Ok(out)
    }
}

impl Lines {
    fn of(shape: &Shape, hall_w: f64) -> Self {
        let y_hall0 = lattice(shape.depths[0]);
        let y_hall1 = y_hall0 + lattice(hall_w);
        Lines {
            y_hall0,
            y_hall1,
            y_top: y_hall1 + lattice(shape.depths[1]),
            x_end: lattice(shape.house_w),
        }
    }
}

/// The hallway band, cut into one room per hallway of roughly equal length.
fn lay_out_hallways(
    rng: &mut ChaCha8Rng,
    halls: &[RoomKind],
    lines: &Lines,
    rooms: &mut Vec<(RoomKind, [i64; 4])>,
) {
    let mut x = 0;
    for (h, &kind) in halls.iter().enumerate() {
        let x1 = if h + 1 == halls.len() {
            lines.x_end
        } else {
            let share = lines.x_end / halls.len() as i64;
            x + lattice(cm(share) * uniform(rng, [0.8, 1.2]))
        };
        rooms.push((kind, [x, lines.y_hall0, x1, lines.y_hall1]));
        x = x1;
    }
}
