//! Small grid operations the planners and explorers share: disc dilation of a
//! binary mask, bounding boxes, and stamping discs.

/// Offsets (di, dj) of the cells of a disc of `radius` cells (skimage's
/// `disk(radius)`: |d|² ≤ r²).
pub fn disc_offsets(radius: i32) -> Vec<(i32, i32)> {
    let mut v = Vec::new();
    for dj in -radius..=radius {
        for di in -radius..=radius {
            if di * di + dj * dj <= radius * radius {
                v.push((di, dj));
            }
        }
    }
    v
}

/// `out[k] = true` for every cell within the disc of any `true` cell of `mask`,
/// restricted to the window `[i0, i1) × [j0, j1)`. Cost is proportional to the set
/// cells times the disc, not to the window.
pub fn dilate_into(
    mask: &[bool],
    width: usize,
    window: [usize; 4],
    offsets: &[(i32, i32)],
    out: &mut [bool],
) {
    let [i0, j0, i1, j1] = window;
    for j in j0..j1 {
        for i in i0..i1 {
            if !mask[j * width + i] {
                continue;
            }
            for &(di, dj) in offsets {
                let (ni, nj) = (i as i32 + di, j as i32 + dj);
                if ni >= i0 as i32 && nj >= j0 as i32 && ni < i1 as i32 && nj < j1 as i32 {
                    out[nj as usize * width + ni as usize] = true;
                }
            }
        }
    }
}

/// Bounding box [i0, j0, i1, j1) (exclusive ends) of the cells where `pred` holds,
/// or `None`.
pub fn bbox(
    width: usize,
    height: usize,
    mut pred: impl FnMut(usize) -> bool,
) -> Option<[usize; 4]> {
    let mut b = [usize::MAX, usize::MAX, 0, 0];
    let mut any = false;
    for j in 0..height {
        for i in 0..width {
            if pred(j * width + i) {
                any = true;
                b[0] = b[0].min(i);
                b[1] = b[1].min(j);
                b[2] = b[2].max(i + 1);
                b[3] = b[3].max(j + 1);
            }
        }
    }
    any.then_some(b)
}

/// Bounding box [i0, j0, i1, j1) of the cells of `values` at or above `threshold`,
/// or `None`. The same as `bbox` with that predicate, but row by row with a test
/// the compiler vectorises: it runs every planning step over the whole map.
pub fn bbox_at_least(
    width: usize,
    height: usize,
    values: &[f32],
    threshold: f32,
) -> Option<[usize; 4]> {
    let mut b = [usize::MAX, usize::MAX, 0, 0];
    for (j, row) in values.chunks(width.max(1)).take(height).enumerate() {
        if row.iter().fold(f32::MIN, |m, &v| m.max(v)) < threshold {
            continue;
        }
        let first = row.iter().position(|&v| v >= threshold).unwrap_or(0);
        let last = row.iter().rposition(|&v| v >= threshold).unwrap_or(0);
        b = [
            b[0].min(first),
            b[1].min(j),
            b[2].max(last + 1),
            b[3].max(j + 1),
        ];
    }
    (b[0] != usize::MAX).then_some(b)
}

/// The smallest window `[i0, j0, i1, j1)` holding `span` (if any) and `window`:
/// the cells an incremental map has scanned so far.
pub fn union_window(span: Option<[usize; 4]>, window: [usize; 4]) -> [usize; 4] {
    match span {
        Some(s) => [
            s[0].min(window[0]),
            s[1].min(window[1]),
            s[2].max(window[2]),
            s[3].max(window[3]),
        ],
        None => window,
    }
}

/// Grows a window by `margin` cells and includes the cells `extra`, clamped.
pub fn grow_window(
    b: [usize; 4],
    margin: usize,
    extra: &[[u32; 2]],
    width: usize,
    height: usize,
) -> [usize; 4] {
    let mut b = b;
    for c in extra {
        b[0] = b[0].min(c[0] as usize);
        b[1] = b[1].min(c[1] as usize);
        b[2] = b[2].max(c[0] as usize + 1);
        b[3] = b[3].max(c[1] as usize + 1);
    }
    [
        b[0].saturating_sub(margin),
        b[1].saturating_sub(margin),
        (b[2] + margin).min(width),
        (b[3] + margin).min(height),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn disc_matches_skimage_disk_sizes() {
        // skimage.morphology.disk(r).sum() for r = 1, 2, 3: 5, 13, 29.
        assert_eq!(disc_offsets(1).len(), 5);
        assert_eq!(disc_offsets(2).len(), 13);
        assert_eq!(disc_offsets(3).len(), 29);
    }

    #[test]
    fn dilation_grows_a_point_to_a_disc_inside_the_window() {
        let (w, h) = (9, 9);
        let mut m = vec![false; w * h];
        m[4 * w + 4] = true;
        let mut out = vec![false; w * h];
        dilate_into(&m, w, [0, 0, w, h], &disc_offsets(2), &mut out);
        assert_eq!(out.iter().filter(|&&b| b).count(), 13);
        let mut out = vec![false; w * h];
        dilate_into(&m, w, [4, 0, w, h], &disc_offsets(2), &mut out);
        // Half the disc (di >= 0): 5 + 3 + 1 cells.
        assert_eq!(out.iter().filter(|&&b| b).count(), 9);
    }

    #[test]
    fn bbox_and_window() {
        let (w, h) = (10, 8);
        let b = bbox(w, h, |k| k == 2 * w + 3 || k == 5 * w + 7).unwrap();
        assert_eq!(b, [3, 2, 8, 6]);
        assert_eq!(grow_window(b, 2, &[[9, 0]], w, h), [1, 0, 10, 8]);
        assert!(bbox(w, h, |_| false).is_none());
        let mut v = vec![0f32; w * h];
        v[2 * w + 3] = 0.7;
        v[5 * w + 7] = 0.5;
        v[4 * w + 1] = 0.2;
        assert_eq!(bbox_at_least(w, h, &v, 0.5), bbox(w, h, |k| v[k] >= 0.5));
        assert!(bbox_at_least(w, h, &[0.0; 80], 0.5).is_none());
    }
}
