//! The 4-connected components of a grid's passable cells: the cells a fast march
//! from some seeds accepts when it runs to the end ([`crate::fmm`] moves between
//! 4-neighbours over passable cells, and every passable neighbour of an accepted
//! cell gets a finite value). A scanline fill, some twenty times cheaper per cell
//! than a march: the frontier policy asks which regions its march can reach at
//! all, the planner whether its march can reach the agent.

/// A fill's workspace, reused from call to call.
#[derive(Debug, Clone, Default)]
pub struct Flood {
    /// The passable cells the fill has not reached (a copy of the mask, cleared
    /// as it is filled).
    open: Vec<bool>,
    stack: Vec<u32>,
}

impl Flood {
    /// Fills the components of `starts` over the passable cells of a grid
    /// `width` cells wide (`passable`, row-major; a start off the grid or on a
    /// blocked cell is skipped). With a `target`, stops as soon as it is filled
    /// and returns true; otherwise runs to the end and returns whether the
    /// target was filled (false without one).
    ///
    /// A popped cell's run along its row is filled at once, and the runs above
    /// and below it are pushed once each.
    pub fn fill(
        &mut self,
        passable: &[bool],
        width: usize,
        starts: impl IntoIterator<Item = usize>,
        target: Option<usize>,
    ) -> bool {
        let open = &mut self.open;
        open.clear();
        open.extend_from_slice(passable);
        self.stack.clear();
        if width == 0 {
            return false;
        }
        let height = passable.len() / width;
        let cells = width * height;
        for k in starts {
            if k < cells && open[k] {
                self.stack.push(k as u32);
            }
        }
        while let Some(k) = self.stack.pop() {
            let k = k as usize;
            if !open[k] {
                continue;
            }
            let row = k - k % width;
            let l = open[row..k]
                .iter()
                .rposition(|&o| !o)
                .map_or(row, |p| row + p + 1);
            let r = open[k..row + width]
                .iter()
                .position(|&o| !o)
                .map_or(row + width, |p| k + p);
            open[l..r].fill(false);
            if target.is_some_and(|t| (l..r).contains(&t)) {
                return true;
            }
            let (j, span) = (row / width, l - row..r - row);
            for nj in [j.wrapping_sub(1), j + 1] {
                if nj >= height {
                    continue;
                }
                let base = nj * width;
                let mut prev = false;
                for (i, &o) in open[base + span.start..base + span.end].iter().enumerate() {
                    if o && !prev {
                        self.stack.push((base + span.start + i) as u32);
                    }
                    prev = o;
                }
            }
        }
        false
    }

    /// After a [`Flood::fill`] over `passable` that ran to the end: whether cell
    /// `k` was filled.
    pub fn reached(&self, passable: &[bool], k: usize) -> bool {
        passable.get(k).is_some_and(|&p| p) && self.open.get(k).is_some_and(|&o| !o)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rng(seed: u64) -> impl FnMut() -> u64 {
        let mut s = seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1;
        move || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            s
        }
    }

    /// The union of the starts' components, cell by cell over 4-neighbours.
    fn cell_by_cell(passable: &[bool], w: usize, starts: &[usize]) -> Vec<bool> {
        let h = passable.len() / w;
        let mut want = vec![false; w * h];
        let mut stack = starts.to_vec();
        while let Some(k) = stack.pop() {
            if k >= w * h || !passable[k] || want[k] {
                continue;
            }
            want[k] = true;
            let (i, j) = (k % w, k / w);
            if i > 0 {
                stack.push(k - 1);
            }
            if i + 1 < w {
                stack.push(k + 1);
            }
            if j > 0 {
                stack.push(k - w);
            }
            if j + 1 < h {
                stack.push(k + w);
            }
        }
        want
    }

    /// Random grids from open to mostly blocked, one to four starts (some off
    /// the grid or blocked): the fill marks what a cell-by-cell fill marks, and
    /// with a target it answers whether the target is in it.
    #[test]
    fn the_fill_is_the_union_of_the_starts_4_connected_components() {
        let mut flood = Flood::default();
        for seed in 0..1000u64 {
            let mut next = rng(seed);
            let (w, h) = (1 + (next() % 40) as usize, 1 + (next() % 40) as usize);
            let blocked = next() % 70;
            let passable: Vec<bool> = (0..w * h).map(|_| next() % 100 >= blocked).collect();
            let starts: Vec<usize> = (0..1 + next() % 4)
                .map(|_| (next() % (w * h + 3) as u64) as usize)
                .collect();
            let want = cell_by_cell(&passable, w, &starts);
            assert!(!flood.fill(&passable, w, starts.iter().copied(), None));
            let got: Vec<bool> = (0..w * h).map(|k| flood.reached(&passable, k)).collect();
            assert_eq!(got, want, "seed {seed}");
            let target = (next() % (w * h) as u64) as usize;
            let hit = flood.fill(&passable, w, starts.iter().copied(), Some(target));
            assert_eq!(hit, want[target], "seed {seed}, target {target}");
        }
    }

    #[test]
    fn an_empty_grid_fills_nothing() {
        let mut flood = Flood::default();
        assert!(!flood.fill(&[], 0, [0], Some(0)));
        assert!(!flood.fill(&[], 5, [0], Some(0)));
        assert!(!flood.reached(&[], 0));
    }
}
