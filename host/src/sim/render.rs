//! The pinhole RGB-D renderer: RGB, depth and instance images of a house's
//! [`Solids`] from a [`Pose`].
//!
//! # What the images mean
//!
//! * **Depth is z-depth**: the distance along the optical axis (the camera's forward
//!   direction), not the Euclidean range to the point — as habitat's depth sensor.
//!   A fronto-parallel wall has the same depth in every pixel. Depth is **clipped** to
//!   `[min_depth, max_depth]` (habitat clips too): nearer surfaces read `min_depth`,
//!   farther ones `max_depth`. There is no "no return" value.
//! * **RGB and instances ignore the depth range**: what is beyond `max_depth` is still
//!   drawn. Walls enclose the house and the floor (z = 0) and ceiling
//!   (z = `wall_height`) are infinite planes, so every pixel sees some surface.
//! * **Instance ids** follow [`Solid::instance`]: 0 for walls, lintels, floor and
//!   ceiling, `i + 1` for object `i` of the house.
//! * **RGB** is the class colour (walls, floor and ceiling use `classes.structure`)
//!   times Lambert shading under a fixed directional light plus ambient light (side
//!   faces by their normal, top faces and the floor face up, bottom faces and the
//!   ceiling face down), times a deterministic texture: the face's own surface
//!   coordinates are quantised into 5 cm cells and a hash of the cell scales the
//!   brightness by up to ±6 %. Every pixel is a pure function of scene and pose.
//!
//! Camera conventions (intrinsics, pixel centres, level camera) are in
//! [`super::camera`].
//!
//! # How it works
//!
//! Every solid is a vertical prism and the camera is level, so each image column is a
//! vertical fan of rays sharing one horizontal direction `d_u = fwd + x_u · right`
//! (`x_u = (u + 0.5 − cx) / fx`). Parametrised by the forward (z-)depth `t`, the ray of
//! row `v` is at `cam + t · d_u` horizontally and at height `cam_h + t · s_v`
//! (`s_v = (cy − v − 0.5) / fy`). Per column a 2-D slab test against a footprint gives
//! the interval `[t_in, t_out]` the column's rays spend above it; then
//!
//! * the entry side face covers the rows with `z0 ≤ cam_h + t_in · s_v ≤ z1`, all at
//!   depth `t_in`;
//! * a top face below the camera covers the rows with `s_v` between
//!   `(z1 − cam_h) / t_in` and `(z1 − cam_h) / t_out`, at depth `(z1 − cam_h) / s_v`;
//!   a bottom face above the camera (lintels) likewise.
//!
//! A frame is drawn in three passes: (1) for every column, the nearest full-height
//! solid (a wall piece from floor to ceiling); (2) every column gets ceiling, that
//! wall and floor, each pixel written once; (3) every other solid is drawn with a
//! depth test, skipping columns where it lies entirely behind the wall of pass 1.
//! Solids are culled by the columns their footprint (clipped to the near plane)
//! projects to. Floor and ceiling depth depend only on the row and are precomputed.

use super::camera::{CameraConfig, CameraError};
use super::pose::Pose;
use crate::scene::{ClassTable, Solid, Solids};

/// Nearest forward distance the renderer resolves, metres. Surfaces nearer than this
/// (the camera inside a solid) are drawn at this depth, which clipping then reports as
/// `min_depth`.
const NEAR: f32 = 1e-3;

/// Texture cells per metre of surface coordinate (5 cm cells).
const TEX_CELLS_PER_M: f32 = 20.0;
/// Added to quantised coordinates so that they are positive and truncation toward
/// zero is the floor (avoids a libm `floorf` call per pixel); covers ±400 m.
const TEX_OFFSET: f32 = 8192.0;
/// Texture multiplier range in 1/256: 240..=271, i.e. about ±6 % around 1.
const TEX_MIN: u32 = 240;
const TEX_BITS: u32 = 5;

/// Light: direction towards the light (normalised at use), ambient and diffuse weights.
const LIGHT: [f64; 3] = [0.45, 0.3, 0.84];
const AMBIENT: f64 = 0.6;
const DIFFUSE: f64 = 0.4;

/// Texture seeds of the floor and ceiling planes.
const FLOOR_SEED: u32 = 0x0F10_0A5E;
const CEILING_SEED: u32 = 0x0CE1_1A5E;

/// Local faces of a prism, in the order of [`Prism::rgb`]: +x, −x, +y, −y (of the
/// prism's own frame), top, bottom.
const TOP: usize = 4;
const BOTTOM: usize = 5;

/// Poses farther than this from the origin render an empty frame: f32 geometry
/// would no longer be meaningful.
const MAX_COORD: f64 = 1e6;

/// One RGB-D-instance image. Reuse it across frames: once sized, rendering into it
/// allocates nothing. Pixel (u, v) is at index `v * width + u` (`* 3` for `rgb`).
#[derive(Debug, Clone, Default)]
pub struct Frame {
    pub width: usize,
    pub height: usize,
    /// RGB8, row-major.
    pub rgb: Vec<u8>,
    /// Z-depth in metres, clipped to the camera's [min_depth, max_depth].
    pub depth: Vec<f32>,
    /// Instance id per pixel (see the module doc).
    pub instance: Vec<u32>,
    /// Per-frame working memory, kept here rather than in the renderer so that
    /// `Renderer::render` takes `&self` and one renderer can serve several threads,
    /// each rendering into its own frame.
    scratch: Scratch,
}

impl Frame {
    /// A black frame of the given size (depth 0, instance 0).
    pub fn new(width: usize, height: usize) -> Self {
        let mut f = Frame::default();
        f.resize(width, height);
        f
    }

    fn resize(&mut self, width: usize, height: usize) {
        let n = width * height;
        self.width = width;
        self.height = height;
        self.rgb.resize(n * 3, 0);
        self.depth.resize(n, 0.0);
        self.instance.resize(n, 0);
    }

    pub fn rgb_at(&self, u: usize, v: usize) -> [u8; 3] {
        let i = (v * self.width + u) * 3;
        [self.rgb[i], self.rgb[i + 1], self.rgb[i + 2]]
    }

    pub fn depth_at(&self, u: usize, v: usize) -> f32 {
        self.depth[v * self.width + u]
    }

    pub fn instance_at(&self, u: usize, v: usize) -> u32 {
        self.instance[v * self.width + u]
    }
}

#[derive(Debug, Clone, Default)]
struct Scratch {
    /// Solids that may be visible this frame; full-height ones first.
    active: Vec<Active>,
    /// Per column: entry depth of the nearest full-height solid (∞ if none).
    wall_t: Vec<f32>,
    /// Per column: what that solid is and where it was hit.
    wall_hit: Vec<WallHit>,
}

/// A solid prepared for one frame: its footprint in the camera's terms.
#[derive(Debug, Clone, Copy, Default)]
struct Active {
    prism: u32,
    /// Inclusive column range its footprint may cover.
    u0: u32,
    u1: u32,
    /// Smallest forward distance of its footprint (≥ 0): a column whose wall is
    /// nearer cannot see it.
    near: f32,
    /// Camera position in the prism's frame.
    o: [f32; 2],
    /// Camera forward and right in the prism's frame: column u's ray direction there
    /// is `a + x_u · b`.
    a: [f32; 2],
    b: [f32; 2],
}

#[derive(Debug, Clone, Copy, Default)]
struct WallHit {
    prism: u32,
    face: u8,
    /// Texture coordinate along the face at the hit, metres.
    along: f32,
}

/// A solid as the renderer keeps it.
#[derive(Debug, Clone)]
struct Prism {
    center: [f64; 2],
    cos: f64,
    sin: f64,
    corners: [[f64; 2]; 4],
    half: [f32; 2],
    z0: f32,
    z1: f32,
    instance: u32,
    /// Shaded colour of each face (see [`TOP`]), before texture.
    rgb: [[u16; 3]; 6],
    seed: [u32; 6],
}

/// Renders one house with one camera. Cheap to share: `render` takes `&self`.
#[derive(Debug, Clone)]
pub struct Renderer {
    camera: CameraConfig,
    wall_height: f32,
    cam_h: f32,
    fx: f32,
    /// `cy − 0.5`: row v's slope is `(cy_half − v) / fy`.
    cy_half: f32,
    fx64: f64,
    cx64: f64,
    /// Per column: `x_u`.
    col_slope: Vec<f32>,
    /// Per row: `s_v`, `1 / s_v`, and the depth of the floor (s_v ≤ 0) or ceiling
    /// (s_v > 0) in that row (∞ in an exact horizon row).
    row_slope: Vec<f32>,
    row_inv_slope: Vec<f32>,
    bg_depth: Vec<f32>,
    /// First row whose ray does not rise (sees the floor, not the ceiling).
    first_floor_row: usize,
    floor_rgb: [u16; 3],
    ceiling_rgb: [u16; 3],
    /// Full-height solids first (`prisms[..n_full]`), then the rest.
    prisms: Vec<Prism>,
    n_full: usize,
}

impl Renderer {
    /// Prepares `solids` for rendering with `camera`; fails if a camera setting is out
    /// of range (including a camera at or above the ceiling).
    pub fn new(
        solids: &Solids,
        classes: &ClassTable,
        camera: CameraConfig,
    ) -> Result<Renderer, CameraError> {
        camera.validate_for(solids.wall_height)?;
        let (w, h) = (camera.width, camera.height);
        // fy == fx (square pixels), so `fx` serves both directions below.
        let (fx, cy) = (camera.fx(), camera.cy());
        let cam_h = camera.height_m;
        let wall_h = solids.wall_height;
        let col_slope = (0..w).map(|u| camera.column_slope(u) as f32).collect();
        let row_slope: Vec<f32> = (0..h).map(|v| camera.row_slope(v) as f32).collect();
        let row_inv_slope = row_slope.iter().map(|&s| 1.0 / s).collect();
        let bg_depth = (0..h)
            .map(|v| {
                let s = camera.row_slope(v);
                let d = if s > 0.0 {
                    (wall_h - cam_h) / s
                } else {
                    -cam_h / s
                };
                // s == 0 exactly (an odd image height's middle row) gives −0 / 0 or
                // x / 0; make it +∞, the horizon, which clips to max_depth.
                if d.is_finite() && d > 0.0 {
                    d as f32
                } else {
                    f32::INFINITY
                }
            })
            .collect();
        let first_floor_row = (0..h).find(|&v| camera.row_slope(v) <= 0.0).unwrap_or(h);

        let light = normalise3(LIGHT);
        let shade = |n: [f64; 3]| AMBIENT + DIFFUSE * dot3(n, light).max(0.0);
        let st = &classes.structure;
        let mut full = Vec::new();
        let mut rest = Vec::new();
        for (i, s) in solids.solids.iter().enumerate() {
            let base = match s.class {
                Some(c) => classes.get(c).color,
                None => st.wall,
            };
            let p = Prism::new(i, s, base, &shade);
            if f64::from(p.z0) <= 0.0 && f64::from(p.z1) >= wall_h {
                full.push(p);
            } else {
                rest.push(p);
            }
        }
        let n_full = full.len();
        full.extend(rest);
        Ok(Renderer {
            camera,
            wall_height: wall_h as f32,
            cam_h: cam_h as f32,
            fx: fx as f32,
            cy_half: (cy - 0.5) as f32,
            fx64: fx,
            cx64: camera.cx(),
            col_slope,
            row_slope,
            row_inv_slope,
            bg_depth,
            first_floor_row,
            floor_rgb: shaded(st.floor, shade([0.0, 0.0, 1.0])),
            ceiling_rgb: shaded(st.ceiling, shade([0.0, 0.0, -1.0])),
            prisms: full,
            n_full,
        })
    }

    pub fn camera(&self) -> &CameraConfig {
        &self.camera
    }

    /// A frame of this renderer's size.
    pub fn new_frame(&self) -> Frame {
        let mut f = Frame::new(self.camera.width, self.camera.height);
        f.scratch.active.reserve(self.prisms.len());
        f
    }

    /// Renders the view from `pose` into `frame`, resizing it first if it has another
    /// size. A pose with a non-finite component or farther than 10⁶ m from the origin
    /// gives an empty frame: black, depth `max_depth`, instance 0.
    pub fn render(&self, pose: &Pose, frame: &mut Frame) {
        self.render_into::<true>(pose, frame);
    }

    /// [`Renderer::render`] without the colour image: the same depth and instance
    /// images, bit for bit, and `frame.rgb` left empty. The colour pass (texture
    /// hashes and shading of every pixel) is most of a frame's cost, and a mapper
    /// that reads depth and labels only has no use for it.
    pub fn render_geometry(&self, pose: &Pose, frame: &mut Frame) {
        self.render_into::<false>(pose, frame);
    }

    fn render_into<const RGB: bool>(&self, pose: &Pose, frame: &mut Frame) {
        let (w, h) = (self.camera.width, self.camera.height);
        if frame.width != w || frame.height != h || frame.depth.len() != w * h {
            frame.resize(w, h);
        }
        if !RGB {
            frame.rgb.clear();
        } else if frame.rgb.len() != 3 * w * h {
            frame.rgb.resize(3 * w * h, 0);
        }
        let sc = &mut frame.scratch;
        sc.wall_t.resize(w, f32::INFINITY);
        sc.wall_hit.resize(w, WallHit::default());
        if !pose.is_finite() || pose.x.abs() > MAX_COORD || pose.y.abs() > MAX_COORD {
            frame.rgb.fill(0);
            frame.depth.fill(self.camera.max_depth as f32);
            frame.instance.fill(0);
            return;
        }

        let cam = [pose.x, pose.y];
        let fwd = pose.forward();
        let right = pose.right();

        // Which solids can be seen at all, and over which columns.
        sc.active.clear();
        for (i, p) in self.prisms[..self.n_full].iter().enumerate() {
            if let Some(a) = self.prepare(i, p, cam, fwd, right) {
                sc.active.push(a);
            }
        }
        let n_walls = sc.active.len();
        for (i, p) in self.prisms.iter().enumerate().skip(self.n_full) {
            if let Some(a) = self.prepare(i, p, cam, fwd, right) {
                sc.active.push(a);
            }
        }
        // Nearest walls first, so that the `near >= wall_t` test below skips most
        // columns of the walls behind them.
        sc.active[..n_walls].sort_unstable_by(|a, b| a.near.total_cmp(&b.near));

        // Pass 1: nearest full-height solid per column.
        sc.wall_t.fill(f32::INFINITY);
        for act in &sc.active[..n_walls] {
            let p = &self.prisms[act.prism as usize];
            for u in act.u0 as usize..=act.u1 as usize {
                if act.near >= sc.wall_t[u] {
                    continue;
                }
                let d = act.dir(self.col_slope[u]);
                let Some((t_in, t_out, face)) = slab(act.o, d, p.half) else {
                    continue;
                };
                if t_out <= NEAR {
                    continue;
                }
                let t_in = t_in.max(NEAR);
                if t_in < sc.wall_t[u] {
                    sc.wall_t[u] = t_in;
                    sc.wall_hit[u] = WallHit {
                        prism: act.prism,
                        face,
                        along: along(act.o, d, t_in, face),
                    };
                }
            }
        }

        // Pass 2: ceiling, nearest wall, floor.
        let (cam_x, cam_y) = (cam[0] as f32, cam[1] as f32);
        let (fwd32, right32) = (
            [fwd[0] as f32, fwd[1] as f32],
            [right[0] as f32, right[1] as f32],
        );
        let mut out = Out::<RGB> {
            w,
            rgb: &mut frame.rgb,
            depth: &mut frame.depth,
            instance: &mut frame.instance,
        };
        for u in 0..w {
            let x = self.col_slope[u];
            let dw = [fwd32[0] + x * right32[0], fwd32[1] + x * right32[1]];
            let t_w = sc.wall_t[u];
            let (va, vb) = if t_w.is_finite() {
                self.rows(-self.cam_h / t_w, (self.wall_height - self.cam_h) / t_w)
            } else {
                (self.first_floor_row, self.first_floor_row)
            };
            let bg = |v: usize, out: &mut Out<RGB>| {
                let t = self.bg_depth[v];
                let (rgb, seed) = if v < self.first_floor_row {
                    (self.ceiling_rgb, CEILING_SEED)
                } else {
                    (self.floor_rgb, FLOOR_SEED)
                };
                let m = texel(cell(cam_x + t * dw[0]), cell(cam_y + t * dw[1]), seed);
                out.put(u, v, t, rgb, m, 0);
            };
            for v in 0..va {
                bg(v, &mut out);
            }
            if va < vb {
                let hit = sc.wall_hit[u];
                let p = &self.prisms[hit.prism as usize];
                let f = hit.face as usize;
                let (rgb, seed, i) = (p.rgb[f], p.seed[f], cell(hit.along));
                let mut colour = ColumnColour::new(rgb, i, seed);
                for v in va..vb {
                    let z = self.cam_h + t_w * self.row_slope[v];
                    out.put_rgb(u, v, t_w, colour.at(cell(z)), 0);
                }
            }
            for v in vb.max(va)..h {
                bg(v, &mut out);
            }
        }

        // Pass 3: everything else, depth-tested.
        for act in &sc.active[n_walls..] {
            let p = &self.prisms[act.prism as usize];
            for u in act.u0 as usize..=act.u1 as usize {
                let t_w = sc.wall_t[u];
                if act.near >= t_w {
                    continue;
                }
                let d = act.dir(self.col_slope[u]);
                let Some((t_in, t_out, face)) = slab(act.o, d, p.half) else {
                    continue;
                };
                if t_out <= NEAR {
                    continue;
                }
                let t_in = t_in.max(NEAR);
                if t_in >= t_w {
                    continue;
                }
                // Beyond the wall nothing of this solid can be seen.
                let t_out = t_out.min(t_w);
                self.draw_column(&mut out, u, p, act, d, t_in, t_out, face);
            }
        }

        // Clip depth to the sensor range; `max(min)` also maps a NaN (which the
        // geometry above should never produce) to a valid value.
        let (lo, hi) = (self.camera.min_depth as f32, self.camera.max_depth as f32);
        for d in frame.depth.iter_mut() {
            *d = d.max(lo).min(hi);
        }
    }

    /// Draws what column `u`'s rays see of prism `p` (entered at `t_in` through
    /// `face`, left at `t_out`), depth-tested.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn draw_column<const RGB: bool>(
        &self,
        out: &mut Out<RGB>,
        u: usize,
        p: &Prism,
        act: &Active,
        d: [f32; 2],
        t_in: f32,
        t_out: f32,
        face: u8,
    ) {
        let ch = self.cam_h;
        let inst = p.instance;
        // Entry side face: constant depth, texture column fixed by the hit point.
        let (va, vb) = self.rows((p.z0 - ch) / t_in, (p.z1 - ch) / t_in);
        if va < vb {
            let f = face as usize;
            let (rgb, seed) = (p.rgb[f], p.seed[f]);
            let i = cell(along(act.o, d, t_in, face));
            let mut colour = ColumnColour::new(rgb, i, seed);
            for v in va..vb {
                if t_in < out.depth_at(u, v) {
                    let z = ch + t_in * self.row_slope[v];
                    out.put_rgb(u, v, t_in, colour.at(cell(z)), inst);
                }
            }
        }
        // Top face (below the camera) or bottom face (above it): depth varies by row.
        let (dz, f) = if p.z1 < ch {
            (p.z1 - ch, TOP)
        } else if p.z0 > ch {
            (p.z0 - ch, BOTTOM)
        } else {
            return;
        };
        let (s_a, s_b) = (dz / t_in, dz / t_out);
        let (va, vb) = self.rows(s_a.min(s_b), s_a.max(s_b));
        let (rgb, seed) = (p.rgb[f], p.seed[f]);
        for v in va..vb {
            let t = dz * self.row_inv_slope[v];
            // `t > 0` rejects an exact horizon row (1/s = ∞) that rounding let in.
            if t > 0.0 && t < out.depth_at(u, v) {
                let m = texel(cell(act.o[0] + t * d[0]), cell(act.o[1] + t * d[1]), seed);
                out.put(u, v, t, rgb, m, inst);
            }
        }
    }

    /// Rows whose centre ray slope `s_v` lies in `[s_lo, s_hi]`, as a half-open range
    /// clamped to the image: `ceil(cy − 0.5 − fy·s_hi) ..= floor(cy − 0.5 − fy·s_lo)`.
    #[inline(always)]
    fn rows(&self, s_lo: f32, s_hi: f32) -> (usize, usize) {
        let h = self.camera.height as f32;
        let a = ceil_clamped(self.cy_half - self.fx * s_hi, h);
        let b = floor_clamped(self.cy_half - self.fx * s_lo, h) + 1;
        let h = self.camera.height as i32;
        (a.clamp(0, h) as usize, b.clamp(0, h) as usize)
    }

    /// Culls prism `p` for this pose or prepares it for the column loops.
    fn prepare(
        &self,
        index: usize,
        p: &Prism,
        cam: [f64; 2],
        fwd: [f64; 2],
        right: [f64; 2],
    ) -> Option<Active> {
        let w = self.camera.width;
        // Footprint corners in camera terms: forward distance f and rightward offset r.
        let fr = p.corners.map(|c| {
            let (dx, dy) = (c[0] - cam[0], c[1] - cam[1]);
            (dx * fwd[0] + dy * fwd[1], dx * right[0] + dy * right[1])
        });
        let near_plane = f64::from(NEAR);
        if fr.iter().all(|&(f, _)| f <= near_plane) {
            return None; // entirely behind the near plane
        }
        // Horizontal slope range r/f of the footprint clipped to f >= NEAR.
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        let mut grow = |f: f64, r: f64| {
            let s = r / f;
            lo = lo.min(s);
            hi = hi.max(s);
        };
        let mut near = f64::INFINITY;
        for k in 0..4 {
            let (f0, r0) = fr[k];
            let (f1, r1) = fr[(k + 1) % 4];
            if f0 >= near_plane {
                grow(f0, r0);
            }
            if (f0 >= near_plane) != (f1 >= near_plane) {
                let a = (near_plane - f0) / (f1 - f0);
                grow(near_plane, r0 + a * (r1 - r0));
            }
            near = near.min(f0);
        }
        // Column u sees slope x_u = (u + 0.5 − cx) / fx; one column of margin on each
        // side absorbs the f32 rounding of the column loops.
        let col = |s: f64| (self.cx64 + self.fx64 * s - 0.5).clamp(-2.0, w as f64 + 1.0);
        let u0 = col(lo).ceil() as i64 - 1;
        let u1 = col(hi).floor() as i64 + 1;
        let (u0, u1) = (u0.max(0), u1.min(w as i64 - 1));
        if u0 > u1 {
            return None;
        }
        let (dx, dy) = (cam[0] - p.center[0], cam[1] - p.center[1]);
        let local = |x: f64, y: f64| {
            [
                (p.cos * x + p.sin * y) as f32,
                (-p.sin * x + p.cos * y) as f32,
            ]
        };
        Some(Active {
            prism: index as u32,
            u0: u0 as u32,
            u1: u1 as u32,
            near: near.max(0.0) as f32,
            o: local(dx, dy),
            a: local(fwd[0], fwd[1]),
            b: local(right[0], right[1]),
        })
    }
}

impl Active {
    /// Column ray direction (per metre of forward depth) in the prism's frame.
    #[inline(always)]
    fn dir(&self, x_u: f32) -> [f32; 2] {
        [self.a[0] + x_u * self.b[0], self.a[1] + x_u * self.b[1]]
    }
}

impl Prism {
    fn new(index: usize, s: &Solid, base: [u8; 3], shade: &dyn Fn([f64; 3]) -> f64) -> Self {
        let (c, sn) = (s.cos, s.sin);
        // World normals of the local faces +x, −x, +y, −y, top, bottom.
        let normals = [
            [c, sn, 0.0],
            [-c, -sn, 0.0],
            [-sn, c, 0.0],
            [sn, -c, 0.0],
            [0.0, 0.0, 1.0],
            [0.0, 0.0, -1.0],
        ];
        let mut seed = [0u32; 6];
        for (f, sd) in seed.iter_mut().enumerate() {
            *sd = mix((index as u32).wrapping_mul(8).wrapping_add(f as u32) ^ 0x5EED_0000);
        }
        Prism {
            center: s.center,
            cos: c,
            sin: sn,
            corners: s.corners(),
            half: [s.half[0] as f32, s.half[1] as f32],
            z0: s.z0 as f32,
            z1: s.z1 as f32,
            instance: s.instance(),
            rgb: normals.map(|n| shaded(base, shade(n))),
            seed,
        }
    }
}

/// The frame's buffers, written column by column; without `RGB` the colour
/// image is not written, and the colours handed to [`Out::put`] and
/// [`Out::put_rgb`] are never computed (the texture hashes are pure, inlined
/// and unused, so the compiler drops them).
struct Out<'a, const RGB: bool> {
    w: usize,
    rgb: &'a mut [u8],
    depth: &'a mut [f32],
    instance: &'a mut [u32],
}

impl<const RGB: bool> Out<'_, RGB> {
    #[inline(always)]
    fn depth_at(&self, u: usize, v: usize) -> f32 {
        self.depth[v * self.w + u]
    }

    /// Writes one pixel: depth `t`, colour `rgb` scaled by `m`/256, instance `id`.
    #[inline(always)]
    fn put(&mut self, u: usize, v: usize, t: f32, rgb: [u16; 3], m: u32, id: u32) {
        self.put_rgb(u, v, t, texel_rgb(rgb, m), id);
    }

    /// Writes one pixel of colour `px` (what [`texel_rgb`] gave).
    #[inline(always)]
    fn put_rgb(&mut self, u: usize, v: usize, t: f32, px: [u8; 3], id: u32) {
        let i = v * self.w + u;
        self.depth[i] = t;
        self.instance[i] = id;
        if RGB {
            self.rgb[i * 3..i * 3 + 3].copy_from_slice(&px);
        }
    }
}

/// Colour `rgb` scaled by the texture multiplier `m`/256, clamped to a byte.
#[inline(always)]
fn texel_rgb(rgb: [u16; 3], m: u32) -> [u8; 3] {
    rgb.map(|c| ((u32::from(c) * m) >> 8).min(255) as u8)
}

/// The colours down one column of a vertical face (texture column `i`): the rows
/// of a column often fall in one texture cell (5 cm of wall spans two or three
/// rows at 2 m), so the last cell's colour is kept rather than hashed again.
struct ColumnColour {
    rgb: [u16; 3],
    i: i32,
    seed: u32,
    /// The last texture row asked for and its colour; `i32::MIN` at first, which
    /// no row is (`cell` reaches it only for heights below −10⁸ m).
    last: (i32, [u8; 3]),
}

impl ColumnColour {
    #[inline(always)]
    fn new(rgb: [u16; 3], i: i32, seed: u32) -> Self {
        ColumnColour {
            rgb,
            i,
            seed,
            last: (i32::MIN, [0; 3]),
        }
    }

    /// The colour of texture row `j`: `texel_rgb(rgb, texel(i, j, seed))`.
    #[inline(always)]
    fn at(&mut self, j: i32) -> [u8; 3] {
        if j != self.last.0 {
            self.last = (j, texel_rgb(self.rgb, texel(self.i, j, self.seed)));
        }
        self.last.1
    }
}

/// 2-D slab test of the ray `o + t·d` against the box |x| ≤ half[0], |y| ≤ half[1]:
/// `(t_in, t_out, entry face)` if the ray's line meets the box (t_in may be negative
/// when the origin is inside). IEEE semantics handle `d` components of zero: the
/// division gives ±∞ and `min`/`max` ignore the NaN of 0·∞ (a ray grazing a face).
#[inline(always)]
fn slab(o: [f32; 2], d: [f32; 2], half: [f32; 2]) -> Option<(f32, f32, u8)> {
    let ix = 1.0 / d[0];
    let iy = 1.0 / d[1];
    let (x1, x2) = ((-half[0] - o[0]) * ix, (half[0] - o[0]) * ix);
    let (y1, y2) = ((-half[1] - o[1]) * iy, (half[1] - o[1]) * iy);
    let (xn, xf) = (x1.min(x2), x1.max(x2));
    let (yn, yf) = (y1.min(y2), y1.max(y2));
    let t_out = xf.min(yf);
    let (t_in, face) = if xn > yn {
        // Entered through the x face facing the ray: −x when moving towards +x.
        (xn, if d[0] > 0.0 { 1 } else { 0 })
    } else {
        (yn, if d[1] > 0.0 { 3 } else { 2 })
    };
    // Written so that NaN compares false and misses.
    if t_in <= t_out {
        Some((t_in, t_out, face))
    } else {
        None
    }
}

/// Texture coordinate along a side face at the point `o + t·d` of the prism frame:
/// the local coordinate parallel to the face.
#[inline(always)]
fn along(o: [f32; 2], d: [f32; 2], t: f32, face: u8) -> f32 {
    if face < 2 {
        o[1] + t * d[1]
    } else {
        o[0] + t * d[0]
    }
}

/// Texture cell index of a surface coordinate (metres). Saturates for huge or
/// infinite values (`as` never panics), which only occur at the horizon.
#[inline(always)]
fn cell(x: f32) -> i32 {
    (x * TEX_CELLS_PER_M + TEX_OFFSET) as i32
}

/// Brightness multiplier (in 1/256) of texture cell (i, j) of a surface.
#[inline(always)]
fn texel(i: i32, j: i32, seed: u32) -> u32 {
    let h = (i as u32).wrapping_mul(0x9E37_79B1) ^ (j as u32).wrapping_mul(0x85EB_CA77) ^ seed;
    TEX_MIN + (mix(h) >> (32 - TEX_BITS))
}

/// A 32-bit integer finaliser (xorshift-multiply), enough to decorrelate cells.
#[inline(always)]
fn mix(mut h: u32) -> u32 {
    h ^= h >> 16;
    h = h.wrapping_mul(0x7FEB_352D);
    h ^= h >> 15;
    h = h.wrapping_mul(0x846C_A68B);
    h ^ (h >> 16)
}

/// `floor(x)` for x clamped to [−1, hi + 1], without a libm call (baseline x86-64
/// has no rounding instruction). NaN gives 0.
#[inline(always)]
fn floor_clamped(x: f32, hi: f32) -> i32 {
    let x = x.clamp(-1.0, hi + 1.0);
    let t = x as i32; // truncates toward zero
    if t as f32 > x {
        t - 1
    } else {
        t
    }
}

/// `ceil(x)` for x clamped to [−1, hi + 1], without libm. NaN gives 0.
#[inline(always)]
fn ceil_clamped(x: f32, hi: f32) -> i32 {
    let x = x.clamp(-1.0, hi + 1.0);
    let t = x as i32;
    if (t as f32) < x {
        t + 1
    } else {
        t
    }
}

fn shaded(base: [u8; 3], k: f64) -> [u16; 3] {
    base.map(|c| (f64::from(c) * k).round().clamp(0.0, 255.0) as u16)
}

fn dot3(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn normalise3(a: [f64; 3]) -> [f64; 3] {
    let n = dot3(a, a).sqrt();
    a.map(|x| x / n)
}

#[cfg(test)]
mod tests;
