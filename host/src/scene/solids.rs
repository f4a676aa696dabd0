//! A house compiled into oriented boxes: walls split at doorways (plus a lintel over
//! each doorway) and every object. Each solid is a vertical prism: a rectangle in the
//! floor plane, rotated about z, extruded from `z0` to `z1`.
//!
//! The renderer, the traversability grid and validation all read [`Solids`], so the
//! three can never disagree about where a wall is.

use super::classes::{ClassId, ClassTable};
use super::house::House;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SolidKind {
    /// Part of a wall (index into `house.walls`).
    Wall(usize),
    /// The lintel above a doorway of a wall.
    Lintel(usize),
    /// An object (index into `house.objects`); its instance id is index + 1.
    Object(usize),
}

#[derive(Debug, Clone, Copy)]
pub struct Solid {
    pub center: [f64; 2],
    /// Half extents along the solid's own x and y axes.
    pub half: [f64; 2],
    /// Rotation about z, radians (cached cos / sin).
    pub yaw: f64,
    pub cos: f64,
    pub sin: f64,
    pub z0: f64,
    pub z1: f64,
    pub kind: SolidKind,
    /// The object's class; `None` for walls and lintels.
    pub class: Option<ClassId>,
}

impl Solid {
    pub fn new(center: [f64; 2], size: [f64; 2], yaw: f64, z: [f64; 2], kind: SolidKind) -> Self {
        Solid {
            center,
            half: [size[0] / 2.0, size[1] / 2.0],
            yaw,
            cos: yaw.cos(),
            sin: yaw.sin(),
            z0: z[0],
            z1: z[1],
            kind,
            class: None,
        }
    }

    /// A world point in the solid's frame (x along its first axis).
    pub fn to_local(&self, p: [f64; 2]) -> [f64; 2] {
        let (dx, dy) = (p[0] - self.center[0], p[1] - self.center[1]);
        [
            self.cos * dx + self.sin * dy,
            -self.sin * dx + self.cos * dy,
        ]
    }

    /// The four footprint corners in world coordinates, counter-clockwise.
    pub fn corners(&self) -> [[f64; 2]; 4] {
        let [hx, hy] = self.half;
        [[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]].map(|[x, y]| {
            [
                self.center[0] + self.cos * x - self.sin * y,
                self.center[1] + self.sin * x + self.cos * y,
            ]
        })
    }

    /// Euclidean distance in the floor plane from `p` to the footprint (0 inside).
    pub fn footprint_distance(&self, p: [f64; 2]) -> f64 {
        let [lx, ly] = self.to_local(p);
        let dx = (lx.abs() - self.half[0]).max(0.0);
        let dy = (ly.abs() - self.half[1]).max(0.0);
        (dx * dx + dy * dy).sqrt()
    }

    /// Distance from a point inside the footprint to its boundary (0 outside).
    pub fn footprint_distance_inside(&self, p: [f64; 2]) -> f64 {
        let [lx, ly] = self.to_local(p);
        (self.half[0] - lx.abs())
            .min(self.half[1] - ly.abs())
            .max(0.0)
    }

    /// Whether the segment a → b passes through the footprint shrunk by `tolerance`
    /// on every side (so that touching a face does not count): Liang–Barsky
    /// clipping in the solid's frame.
    pub fn segment_crosses(&self, a: [f64; 2], b: [f64; 2], tolerance: f64) -> bool {
        let la = self.to_local(a);
        let lb = self.to_local(b);
        let d = [lb[0] - la[0], lb[1] - la[1]];
        let (mut t0, mut t1) = (0.0f64, 1.0f64);
        for axis in 0..2 {
            let h = self.half[axis] - tolerance;
            if h <= 0.0 {
                return false;
            }
            if d[axis].abs() < 1e-12 {
                if la[axis].abs() >= h {
                    return false;
                }
                continue;
            }
            let (mut ta, mut tb) = ((-h - la[axis]) / d[axis], (h - la[axis]) / d[axis]);
            if ta > tb {
                std::mem::swap(&mut ta, &mut tb);
            }
            t0 = t0.max(ta);
            t1 = t1.min(tb);
            if t0 >= t1 {
                return false;
            }
        }
        true
    }

    /// Axis-aligned bounds of the footprint: [min_x, min_y, max_x, max_y].
    pub fn bounds(&self) -> [f64; 4] {
        let ex = self.half[0] * self.cos.abs() + self.half[1] * self.sin.abs();
        let ey = self.half[0] * self.sin.abs() + self.half[1] * self.cos.abs();
        [
            self.center[0] - ex,
            self.center[1] - ey,
            self.center[0] + ex,
            self.center[1] + ey,
        ]
    }

    pub fn is_structure(&self) -> bool {
        !matches!(self.kind, SolidKind::Object(_))
    }

    /// Instance id of this solid in instance images (0 for walls and lintels).
    pub fn instance(&self) -> u32 {
        match self.kind {
            SolidKind::Object(i) => i as u32 + 1,
            _ => 0,
        }
    }
}

#[derive(Debug, Clone)]
pub struct Solids {
    pub solids: Vec<Solid>,
    pub wall_height: f64,
    /// Bounds of everything (walls included): [min_x, min_y, max_x, max_y].
    pub bounds: [f64; 4],
}

impl Solids {
    /// Compiles a house that passed [`House::load`]'s checks.
    pub fn build(house: &House, classes: &ClassTable) -> Self {
        let mut solids = Vec::new();
        let t = house.wall_thickness;
        let h = house.wall_height;
        for (wi, w) in house.walls.iter().enumerate() {
            let (dx, dy) = (w.to[0] - w.from[0], w.to[1] - w.from[1]);
            let len = (dx * dx + dy * dy).sqrt();
            let (ux, uy) = (dx / len, dy / len);
            let yaw = dy.atan2(dx);
            let at = |s: f64| [w.from[0] + ux * s, w.from[1] + uy * s];
            // Pieces between openings; the end pieces reach t/2 past the end points so
            // that walls meeting at a corner close it.
            let mut openings: Vec<(f64, f64, f64)> = w
                .doorways
                .iter()
                .map(|d| (d.at - d.width / 2.0, d.at + d.width / 2.0, d.height))
                .collect();
            openings.sort_by(|a, b| a.0.total_cmp(&b.0));
            let mut start = -t / 2.0;
            let mut push_piece = |a: f64, b: f64, z: [f64; 2], kind: SolidKind| {
                if b - a > 1e-6 {
                    let c = at((a + b) / 2.0);
                    solids.push(Solid::new(c, [b - a, t], yaw, z, kind));
                }
            };
            for &(a, b, dh) in &openings {
                push_piece(start, a, [0.0, h], SolidKind::Wall(wi));
                if dh < h {
                    push_piece(a, b, [dh, h], SolidKind::Lintel(wi));
                }
                start = start.max(b);
            }
            push_piece(start, len + t / 2.0, [0.0, h], SolidKind::Wall(wi));
        }
        for (oi, o) in house.objects.iter().enumerate() {
            let mut s = Solid::new(
                [o.position[0], o.position[1]],
                [o.size[0], o.size[1]],
                o.rotation.to_radians(),
                [o.position[2], o.position[2] + o.size[2]],
                SolidKind::Object(oi),
            );
            s.class = classes.id(&o.class);
            solids.push(s);
        }
        let mut bounds = [f64::MAX, f64::MAX, f64::MIN, f64::MIN];
        let mut grow = |p: [f64; 2]| {
            bounds[0] = bounds[0].min(p[0]);
            bounds[1] = bounds[1].min(p[1]);
            bounds[2] = bounds[2].max(p[0]);
            bounds[3] = bounds[3].max(p[1]);
        };
        for s in &solids {
            let b = s.bounds();
            grow([b[0], b[1]]);
            grow([b[2], b[3]]);
        }
        for r in &house.rooms {
            r.outline.iter().for_each(|&p| grow(p));
        }
        Solids {
            solids,
            wall_height: h,
            bounds,
        }
    }

    /// The solid of object `index`.
    pub fn object(&self, index: usize) -> Option<&Solid> {
        self.solids
            .iter()
            .find(|s| s.kind == SolidKind::Object(index))
    }
}
