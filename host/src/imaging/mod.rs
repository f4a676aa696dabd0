//! Pictures: sensor frames as PNG files and top-down maps of houses with a legend.
//!
//! Depth is written as 16-bit millimetres and instance ids as 16-bit values, so the
//! files can be read back exactly; everything else is 8-bit RGB for people.

pub mod episode_map;

use std::path::Path;

use image::{ImageBuffer, Luma, Rgb, RgbImage};

use crate::scene::{ClassId, ClassTable, Group, House, SolidKind, Solids};

#[derive(Debug, thiserror::Error)]
#[error("cannot write {path}: {source}")]
pub struct ImageError {
    path: String,
    #[source]
    source: image::ImageError,
}

fn save<P, C>(img: &ImageBuffer<P, C>, path: &Path) -> Result<(), ImageError>
where
    P: image::PixelWithColorType,
    [P::Subpixel]: image::EncodableLayout,
    C: std::ops::Deref<Target = [P::Subpixel]>,
{
    img.save(path).map_err(|source| ImageError {
        path: path.display().to_string(),
        source,
    })
}

pub fn save_rgb(path: &Path, w: usize, h: usize, rgb: &[u8]) -> Result<(), ImageError> {
    let img = RgbImage::from_raw(w as u32, h as u32, rgb.to_vec()).expect("rgb buffer of w*h*3");
    save(&img, path)
}

/// Depth in metres to 16-bit millimetres (rounded, saturating).
pub fn depth_to_mm(depth: &[f32]) -> Vec<u16> {
    depth
        .iter()
        .map(|&d| (d as f64 * 1000.0).round().clamp(0.0, u16::MAX as f64) as u16)
        .collect()
}

pub fn save_depth_mm(path: &Path, w: usize, h: usize, depth: &[f32]) -> Result<(), ImageError> {
    let img: ImageBuffer<Luma<u16>, Vec<u16>> =
        ImageBuffer::from_raw(w as u32, h as u32, depth_to_mm(depth)).expect("w*h depth");
    save(&img, path)
}

pub fn save_instances(path: &Path, w: usize, h: usize, inst: &[u32]) -> Result<(), ImageError> {
    let data: Vec<u16> = inst
        .iter()
        .map(|&i| i.min(u16::MAX as u32) as u16)
        .collect();
    let img: ImageBuffer<Luma<u16>, Vec<u16>> =
        ImageBuffer::from_raw(w as u32, h as u32, data).expect("w*h instances");
    save(&img, path)
}

/// The RGB frame dimmed, with every labelled pixel painted in its class colour.
pub fn detections_image(
    w: usize,
    h: usize,
    rgb: &[u8],
    labels: &[u16],
    classes: &ClassTable,
) -> RgbImage {
    let mut img = RgbImage::new(w as u32, h as u32);
    for (k, px) in img.pixels_mut().enumerate() {
        let l = labels[k];
        *px = if l == 0 || l as usize > classes.len() {
            Rgb([rgb[3 * k] / 3, rgb[3 * k + 1] / 3, rgb[3 * k + 2] / 3])
        } else {
            Rgb(classes.get(ClassId(l - 1)).color)
        };
    }
    img
}

pub fn save_image(path: &Path, img: &RgbImage) -> Result<(), ImageError> {
    save(img, path)
}

/// Draws `text` with the 8×8 bitmap font at (x, y), `scale` pixels per font pixel.
pub fn draw_text(img: &mut RgbImage, x: i64, y: i64, text: &str, color: [u8; 3], scale: u32) {
    use font8x8::legacy::BASIC_LEGACY;
    let mut cx = x;
    for ch in text.chars() {
        let glyph = BASIC_LEGACY.get(ch as usize).copied().unwrap_or([0; 8]);
        for (row, bits) in glyph.iter().enumerate() {
            for col in 0..8 {
                if bits >> col & 1 == 1 {
                    for sy in 0..scale {
                        for sx in 0..scale {
                            put(
                                img,
                                cx + (col * scale + sx) as i64,
                                y + (row as u32 * scale + sy) as i64,
                                color,
                            );
                        }
                    }
                }
            }
        }
        cx += 8 * scale as i64;
    }
}

pub fn put(img: &mut RgbImage, x: i64, y: i64, c: [u8; 3]) {
    if x >= 0 && y >= 0 && (x as u32) < img.width() && (y as u32) < img.height() {
        img.put_pixel(x as u32, y as u32, Rgb(c));
    }
}

pub fn fill_rect(img: &mut RgbImage, x0: i64, y0: i64, x1: i64, y1: i64, c: [u8; 3]) {
    for y in y0.max(0)..y1.min(img.height() as i64) {
        for x in x0.max(0)..x1.min(img.width() as i64) {
            img.put_pixel(x as u32, y as u32, Rgb(c));
        }
    }
}

/// A top-down picture of a house: floor, walls, objects in class colours, a legend.
pub struct TopDown {
    pub image: RgbImage,
    /// World bounds shown: [min_x, min_y, max_x, max_y].
    pub bounds: [f64; 4],
    pub px_per_m: f64,
    /// Width of the map part (the legend is to its right).
    pub map_width: u32,
}

impl TopDown {
    /// World point to pixel (y grows down, so north is up).
    pub fn to_px(&self, p: [f64; 2]) -> (i64, i64) {
        (
            ((p[0] - self.bounds[0]) * self.px_per_m).floor() as i64,
            ((self.bounds[3] - p[1]) * self.px_per_m).floor() as i64,
        )
    }

    pub fn draw(house: &House, solids: &Solids, classes: &ClassTable, px_per_m: f64) -> TopDown {
        let m = 0.3;
        let b = solids.bounds;
        let bounds = [b[0] - m, b[1] - m, b[2] + m, b[3] + m];
        let map_w = ((bounds[2] - bounds[0]) * px_per_m).ceil() as u32;
        let map_h = ((bounds[3] - bounds[1]) * px_per_m).ceil() as u32;
        let present: Vec<ClassId> = {
            let mut v: Vec<ClassId> = house.object_classes(classes);
            v.sort();
            v.dedup();
            v
        };
        let legend_w = 250;
        let legend_h = 24 + 14 * present.len() as u32 + 10;
        let mut image =
            RgbImage::from_pixel(map_w + legend_w, map_h.max(legend_h), Rgb([255, 255, 255]));
        let mut td = TopDown {
            image: RgbImage::new(1, 1),
            bounds,
            px_per_m,
            map_width: map_w,
        };
        // Floor: pixel centres inside a room outline.
        let floor = classes.structure.floor.map(|c| 255 - (255 - c) / 4);
        for py in 0..map_h {
            for px in 0..map_w {
                let p = [
                    bounds[0] + (px as f64 + 0.5) / px_per_m,
                    bounds[3] - (py as f64 + 0.5) / px_per_m,
                ];
                if house
                    .rooms
                    .iter()
                    .any(|r| crate::scene::house::point_in_polygon(p, &r.outline))
                {
                    image.put_pixel(px, py, Rgb(floor));
                }
            }
        }
        // Solids, lowest top first so that objects standing on others stay visible.
        let mut order: Vec<usize> = (0..solids.solids.len()).collect();
        order.sort_by(|&a, &b| solids.solids[a].z1.total_cmp(&solids.solids[b].z1));
        for &k in &order {
            let s = &solids.solids[k];
            let color = match (s.kind, s.class) {
                (SolidKind::Lintel(_), _) => continue,
                (SolidKind::Object(_), Some(c)) => classes.get(c).color,
                _ => [60, 60, 60],
            };
            let sb = s.bounds();
            let (x0, y1) = td.to_px([sb[0], sb[1]]);
            let (x1, y0) = td.to_px([sb[2], sb[3]]);
            // Small objects get a minimum size so that they can be seen.
            let grow = match s.class {
                Some(c) if classes.group(c) == Group::Small => 0.06,
                _ => 0.0,
            };
            for py in y0 - 3..=y1 + 3 {
                for px in x0 - 3..=x1 + 3 {
                    let p = [
                        bounds[0] + (px as f64 + 0.5) / px_per_m,
                        bounds[3] - (py as f64 + 0.5) / px_per_m,
                    ];
                    let d = s.footprint_distance(p);
                    if d <= grow {
                        let outline = s.footprint_distance_inside(p) < 1.5 / px_per_m;
                        let c = if outline && s.class.is_some() {
                            color.map(|v| v / 2)
                        } else {
                            color
                        };
                        put(&mut image, px, py, c);
                    }
                }
            }
        }
        // Legend.
        let lx = map_w as i64 + 10;
        draw_text(&mut image, lx, 6, &house.name, [0, 0, 0], 1);
        for (n, &c) in present.iter().enumerate() {
            let y = 24 + 14 * n as i64;
            fill_rect(&mut image, lx, y, lx + 10, y + 10, classes.get(c).color);
            let label = format!("{} ({})", classes.name(c), classes.group(c).name());
            draw_text(&mut image, lx + 16, y + 1, &label, [0, 0, 0], 1);
        }
        td.image = image;
        td
    }

    /// Draws a polyline of world points.
    pub fn polyline(&mut self, pts: &[[f64; 2]], c: [u8; 3]) {
        for w in pts.windows(2) {
            let (a, b) = (self.to_px(w[0]), self.to_px(w[1]));
            let n = (a.0 - b.0).abs().max((a.1 - b.1).abs()).max(1);
            for k in 0..=n {
                let t = k as f64 / n as f64;
                let x = a.0 as f64 + t * (b.0 - a.0) as f64;
                let y = a.1 as f64 + t * (b.1 - a.1) as f64;
                put(&mut self.image, x.round() as i64, y.round() as i64, c);
            }
        }
    }

    pub fn marker(&mut self, p: [f64; 2], r: i64, c: [u8; 3]) {
        let (x, y) = self.to_px(p);
        for dy in -r..=r {
            for dx in -r..=r {
                if dx * dx + dy * dy <= r * r && x + dx < self.map_width as i64 {
                    put(&mut self.image, x + dx, y + dy, c);
                }
            }
        }
    }
}
