//! How large a house file may be, checked by `House::parse` before anything is
//! compiled or allocated.
//!
//! The ground-truth grids cost memory in proportion to the house's extent (a 5 cm
//! grid of a 10 km house is 4·10¹⁰ cells, which aborts the process), and validation
//! and the grids cost time in proportion to the number of things in the house (every
//! object pair is tested for overlap). So the extent and the counts are bounded here,
//! with errors that name the file, the field, the value and the limit, instead of
//! running out of memory later. The limits are generous: the checked-in houses are
//! 11–14 m × 10–12 m with 8–12 rooms, 25–37 walls and 60–75 objects.

use std::path::Path;

use super::error::SceneError;
use super::house::House;

/// Largest extent of a house along x and along y, metres: room outlines, walls (with
/// their thickness) and object footprints together. 40 m keeps the 5 cm grids under
/// a million cells.
pub const MAX_HOUSE_EXTENT: f64 = 40.0;
/// Largest diagonal of a house's bounding box (the same extent as
/// [`MAX_HOUSE_EXTENT`]), metres. Any two points of an accepted house are then at
/// most 40 m apart, so every point is within 40 m of any start whatever the start
/// heading: the reach the mappers' maps are sized for
/// (`navlab_plugin_api::HOUSE_REACH_M`; the default map is ±40.8 m).
pub const MAX_HOUSE_DIAGONAL: f64 = 40.0;
/// Most `[[room]]` tables in a house.
pub const MAX_ROOMS: usize = 100;
/// Most points in one room outline.
pub const MAX_OUTLINE_POINTS: usize = 64;
/// Most `[[wall]]` tables in a house.
pub const MAX_WALLS: usize = 1_000;
/// Most doorways in one wall.
pub const MAX_DOORWAYS_PER_WALL: usize = 16;
/// Most `[[object]]` tables in a house (validation tests every pair for overlap).
pub const MAX_OBJECTS: usize = 2_000;
/// Largest house file, bytes; checked before the TOML is parsed. A house at every
/// other limit is about 1 MB.
pub const MAX_FILE_BYTES: usize = 16 * 1024 * 1024;

/// The size of a house file's text against [`MAX_FILE_BYTES`].
pub fn check_file_size(path: &Path, text: &str) -> Result<(), SceneError> {
    if text.len() > MAX_FILE_BYTES {
        return Err(SceneError::invalid(
            path,
            format!(
                "the file is {} bytes, more than the limit of {MAX_FILE_BYTES} bytes for a house file (scene::limits::MAX_FILE_BYTES)",
                text.len()
            ),
        ));
    }
    Ok(())
}

/// The numbers of rooms, outline points, walls, doorways and objects against their
/// limits; cheap, so it runs before any per-item check.
pub fn check_counts(path: &Path, house: &House) -> Result<(), SceneError> {
    let over = |what: String, limit: usize, name: &str| {
        SceneError::invalid(
            path,
            format!("{what}, more than the limit of {limit} (scene::limits::{name})"),
        )
    };
    if house.rooms.len() > MAX_ROOMS {
        return Err(over(
            format!("the house has {} `[[room]]` tables", house.rooms.len()),
            MAX_ROOMS,
            "MAX_ROOMS",
        ));
    }
    if let Some(r) = house
        .rooms
        .iter()
        .find(|r| r.outline.len() > MAX_OUTLINE_POINTS)
    {
        return Err(over(
            format!(
                "room `{}`: its `outline` has {} points",
                r.id,
                r.outline.len()
            ),
            MAX_OUTLINE_POINTS,
            "MAX_OUTLINE_POINTS",
        ));
    }
    if house.walls.len() > MAX_WALLS {
        return Err(over(
            format!("the house has {} `[[wall]]` tables", house.walls.len()),
            MAX_WALLS,
            "MAX_WALLS",
        ));
    }
    if let Some((i, w)) = house
        .walls
        .iter()
        .enumerate()
        .find(|(_, w)| w.doorways.len() > MAX_DOORWAYS_PER_WALL)
    {
        return Err(over(
            format!(
                "wall {i}: its `doorways` list has {} entries",
                w.doorways.len()
            ),
            MAX_DOORWAYS_PER_WALL,
            "MAX_DOORWAYS_PER_WALL",
        ));
    }
    if house.objects.len() > MAX_OBJECTS {
        return Err(over(
            format!("the house has {} `[[object]]` tables", house.objects.len()),
            MAX_OBJECTS,
            "MAX_OBJECTS",
        ));
    }
    Ok(())
}

/// The house's extent along x and y against [`MAX_HOUSE_EXTENT`], and the
/// diagonal of its bounding box against [`MAX_HOUSE_DIAGONAL`]; needs finite
/// coordinates and sizes (checked first by `House::parse`). The error names the two
/// things farthest apart along the axis that is too long (or, for the diagonal,
/// what reaches each side of the box).
pub fn check_extent(path: &Path, house: &House) -> Result<(), SceneError> {
    // Per axis: (min, what reaches it, max, what reaches it).
    let mut ext: [(f64, String, f64, String); 2] = std::array::from_fn(|_| {
        (
            f64::INFINITY,
            String::new(),
            f64::NEG_INFINITY,
            String::new(),
        )
    });
    let mut grow = |lo: [f64; 2], hi: [f64; 2], what: &dyn Fn() -> String| {
        for a in 0..2 {
            if lo[a] < ext[a].0 {
                ext[a].0 = lo[a];
                ext[a].1 = what();
            }
            if hi[a] > ext[a].2 {
                ext[a].2 = hi[a];
                ext[a].3 = what();
            }
        }
    };
    for r in &house.rooms {
        for (k, p) in r.outline.iter().enumerate() {
            grow(*p, *p, &|| format!("room `{}` outline point {k}", r.id));
        }
    }
    // Wall pieces reach half a thickness past the centre line and its ends.
    let t = house.wall_thickness / 2.0;
    for (i, w) in house.walls.iter().enumerate() {
        for (end, p) in [("from", w.from), ("to", w.to)] {
            grow([p[0] - t, p[1] - t], [p[0] + t, p[1] + t], &|| {
                format!("wall {i} `{end}`")
            });
        }
    }
    for o in &house.objects {
        let (s, c) = o.rotation.to_radians().sin_cos();
        let (hx, hy) = (o.size[0] / 2.0, o.size[1] / 2.0);
        let e = [hx * c.abs() + hy * s.abs(), hx * s.abs() + hy * c.abs()];
        let p = o.position;
        grow(
            [p[0] - e[0], p[1] - e[1]],
            [p[0] + e[0], p[1] + e[1]],
            &|| format!("object `{}`", o.id),
        );
    }
    for (a, axis) in ["x", "y"].iter().enumerate() {
        let (lo, lo_what, hi, hi_what) = &ext[a];
        let span = hi - lo;
        if span > MAX_HOUSE_EXTENT {
            return Err(SceneError::invalid(
                path,
                format!(
                    "the house spans {span:.2} m along {axis} (from {lo_what} at {axis} = {lo:.2} to {hi_what} at {axis} = {hi:.2}), more than the limit of {MAX_HOUSE_EXTENT} m per side (scene::limits::MAX_HOUSE_EXTENT)"
                ),
            ));
        }
    }
    let (sx, sy) = (ext[0].2 - ext[0].0, ext[1].2 - ext[1].0);
    let diagonal = sx.hypot(sy);
    if diagonal > MAX_HOUSE_DIAGONAL {
        return Err(SceneError::invalid(
            path,
            format!(
                "the house's bounding box is {sx:.2} m × {sy:.2} m (x from {} to {}, y from {} to {}): its diagonal is {diagonal:.2} m, more than the limit of {MAX_HOUSE_DIAGONAL} m (scene::limits::MAX_HOUSE_DIAGONAL; every point must be within that reach of any start)",
                ext[0].1, ext[0].3, ext[1].1, ext[1].3
            ),
        ));
    }
    Ok(())
}
