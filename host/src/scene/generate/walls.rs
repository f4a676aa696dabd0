//! Stage 2, *walls*: every room edge becomes wall, each stretch between the same two
//! rooms (or a room and the outside) exactly once.

use std::collections::BTreeSet;

use super::numbers::cm;
use super::rooms::PlanRoom;

/// A straight wall on a lattice line between two regions (rooms or the outside).
pub(super) struct PlanWall {
    pub(super) vertical: bool,
    /// x of a vertical wall, y of a horizontal one (cm).
    pub(super) line: i64,
    pub(super) start: i64,
    pub(super) end: i64,
    /// The room west / south of the wall and the room east / north of it.
    pub(super) sides: [Option<usize>; 2],
}

impl PlanWall {
    pub(super) fn len(&self) -> f64 {
        cm(self.end - self.start)
    }
    /// The world point of lattice coordinate `a` (cm) along the wall; exact, unlike
    /// `point(len)`, which would write 6.3999999999999995 for 6.4.
    pub(super) fn lattice_point(&self, a: i64) -> [f64; 2] {
        if self.vertical {
            [cm(self.line), cm(a)]
        } else {
            [cm(a), cm(self.line)]
        }
    }
    /// World point `s` metres along the wall from its start.
    pub(super) fn point(&self, s: f64) -> [f64; 2] {
        let (l, a) = (cm(self.line), cm(self.start) + s);
        if self.vertical {
            [l, a]
        } else {
            [a, l]
        }
    }
}

/// Walls on every room edge: per lattice line, the elementary stretches between
/// breakpoints, merged while the regions on both sides stay the same.
pub(super) fn plan_walls(plan: &[PlanRoom]) -> Vec<PlanWall> {
    let mut walls = Vec::new();
    for vertical in [true, false] {
        // For vertical lines the line coordinate is x (rect[0] / rect[2]) and the
        // extent is y (rect[1]..rect[3]); horizontal is the transpose.
        let (lo, hi, s0, s1) = if vertical { (0, 2, 1, 3) } else { (1, 3, 0, 2) };
        let lines: BTreeSet<i64> = plan.iter().flat_map(|r| [r.rect[lo], r.rect[hi]]).collect();
        for line in lines {
            let mut cuts: BTreeSet<i64> = BTreeSet::new();
            for r in plan {
                if r.rect[lo] == line || r.rect[hi] == line {
                    cuts.insert(r.rect[s0]);
                    cuts.insert(r.rect[s1]);
                }
            }
            let cuts: Vec<i64> = cuts.into_iter().collect();
            let mut current: Option<PlanWall> = None;
            for seg in cuts.windows(2) {
                let (a, b) = (seg[0], seg[1]);
                let covers = |r: &PlanRoom| r.rect[s0] <= a && r.rect[s1] >= b;
                let before = plan.iter().position(|r| r.rect[hi] == line && covers(r));
                let after = plan.iter().position(|r| r.rect[lo] == line && covers(r));
                let sides = [before, after];
                match &mut current {
                    Some(w) if w.sides == sides && w.end == a => w.end = b,
                    _ => {
                        if let Some(w) = current.take() {
                            walls.push(w);
                        }
                        if before.is_some() || after.is_some() {
                            current = Some(PlanWall {
                                vertical,
                                line,
                                start: a,
                                end: b,
                                sides,
                            });
                        }
                    }
                }
            }
            walls.extend(current);
        }
    }
    walls
}
