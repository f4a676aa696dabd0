//! The march's priority queue: a binary min-heap holding each cell at most once.
//!
//! A tentative value usually falls two or three times before its cell is
//! accepted (once per accepted neighbour). A heap without decrease-key pushes a
//! new entry each time and skips the stale ones when they come up: half the pops
//! of a planner's march were stale, and each pop costs a sift through the whole
//! depth of the heap. Here a cell's entry is moved up in place instead, which
//! needs each cell's position in the heap.
//!
//! The keys are unique (the cell index is in their low bits), so the order in
//! which cells leave the heap is fixed by the keys alone: the same as any other
//! min-heap given the same keys, which is what keeps a march's result bit for bit.
//!
//! Measured and not kept (BENCHMARKS.md, 2026-12-23, evening): a 4-ary layout,
//! top-down and bottom-up (no gain), and a radix heap with lazy decrease-key
//! (twice as slow: the keys are float bits over a cell index, so a front's keys
//! share one or two buckets and each pop rescans them).

/// No position: the cell is not in the heap.
const NONE: u32 = u32::MAX;

/// The cell of a key: its low 32 bits.
#[inline]
fn cell(key: u64) -> usize {
    (key & 0xffff_ffff) as usize
}

#[derive(Debug, Clone, Default)]
pub(super) struct CellHeap {
    keys: Vec<u64>,
    /// Cell → its position in `keys`, or [`NONE`]; as long as the largest grid
    /// seen, every entry [`NONE`] when the heap is empty.
    pos: Vec<u32>,
}

impl CellHeap {
    /// Empties the heap and makes room for cells `0..cells`. Costs the entries
    /// left in it, not the grid (positions are reset entry by entry).
    pub(super) fn reset(&mut self, cells: usize) {
        self.clear();
        if self.pos.len() < cells {
            self.pos.resize(cells, NONE);
        }
    }

    pub(super) fn clear(&mut self) {
        for &k in &self.keys {
            self.pos[cell(k)] = NONE;
        }
        self.keys.clear();
    }

    /// The keys in the heap, in no particular order.
    pub(super) fn keys(&self) -> &[u64] {
        &self.keys
    }

    #[inline]
    pub(super) fn peek(&self) -> Option<u64> {
        self.keys.first().copied()
    }

    /// Inserts `key`, or lowers its cell's key to it when the cell is in the heap
    /// with a larger one (a larger `key` than the cell's is ignored).
    #[inline]
    pub(super) fn push_or_decrease(&mut self, key: u64) {
        let c = cell(key);
        let at = self.pos[c];
        let i = if at == NONE {
            self.keys.push(key);
            self.keys.len() - 1
        } else {
            let i = at as usize;
            if key >= self.keys[i] {
                return;
            }
            i
        };
        self.sift_up(i, key);
    }

    /// Removes and returns the smallest key.
    #[inline]
    pub(super) fn pop(&mut self) -> Option<u64> {
        let top = *self.keys.first()?;
        self.pos[cell(top)] = NONE;
        let last = self.keys.pop().expect("not empty");
        if !self.keys.is_empty() {
            self.sift_down_bottom_up(0, last);
        }
        Some(top)
    }

    /// Places `key` at hole `i` or above it.
    #[inline]
    fn sift_up(&mut self, mut i: usize, key: u64) {
        while i > 0 {
            let parent = (i - 1) / 2;
            let p = self.keys[parent];
            if p <= key {
                break;
            }
            self.keys[i] = p;
            self.pos[cell(p)] = i as u32;
            i = parent;
        }
        self.keys[i] = key;
        self.pos[cell(key)] = i as u32;
    }

    /// Places `key` at hole `i` or below it, the bottom-up way (Floyd): the hole
    /// first moves down to a leaf along the smaller children, without comparing
    /// them with `key`, and `key` then rises from there. A pop's `key` is the
    /// heap's last entry, which belongs near the bottom: it rises a level or
    /// two, where the top-down sift compared it at every level on the way down,
    /// a branch that mispredicts once per pop — the top-down loop was the
    /// hottest part of a march. Keys are unique, so the heap pops the same keys
    /// in the same order whichever way it sifts.
    #[inline]
    fn sift_down_bottom_up(&mut self, mut i: usize, key: u64) {
        let n = self.keys.len();
        loop {
            let mut child = 2 * i + 1;
            if child >= n {
                break;
            }
            // The smaller child, without a branch on which it is.
            let right = child + 1;
            if right < n {
                child += (self.keys[right] < self.keys[child]) as usize;
            }
            let c = self.keys[child];
            self.keys[i] = c;
            self.pos[cell(c)] = i as u32;
            i = child;
        }
        self.sift_up(i, key);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeMap;

    proptest::proptest! {
        /// Pops come out as from a reference that keeps each cell's least key
        /// (a sorted map), through any mix of inserts, decreases, ignored
        /// increases, pops and resets.
        #[test]
        fn pops_are_the_least_keys_one_per_cell(
            ops in proptest::collection::vec((0u8..10, 0u32..40, 0u32..1000), 0..400),
        ) {
            let mut heap = CellHeap::default();
            heap.reset(40);
            // Reference: cell → key, and the keys in order.
            let mut by_cell: BTreeMap<u32, u64> = BTreeMap::new();
            for (op, c, v) in ops {
                match op {
                    0..=5 => {
                        let key = ((v as u64) << 32) | c as u64;
                        heap.push_or_decrease(key);
                        let e = by_cell.entry(c).or_insert(key);
                        *e = (*e).min(key);
                    }
                    6..=8 => {
                        let want = by_cell.values().min().copied();
                        proptest::prop_assert_eq!(heap.peek(), want);
                        proptest::prop_assert_eq!(heap.pop(), want);
                        if let Some(k) = want {
                            by_cell.remove(&(cell(k) as u32));
                        }
                    }
                    _ => {
                        heap.reset(40);
                        by_cell.clear();
                    }
                }
                proptest::prop_assert_eq!(heap.keys().len(), by_cell.len());
                // Every entry's position is where it sits, and it is no smaller
                // than its parent (the heap order that the pops rely on).
                for (i, &k) in heap.keys().iter().enumerate() {
                    proptest::prop_assert_eq!(heap.pos[cell(k)] as usize, i);
                    if i > 0 {
                        proptest::prop_assert!(heap.keys()[(i - 1) / 2] < k);
                    }
                }
            }
            let mut rest = Vec::new();
            while let Some(k) = heap.pop() {
                rest.push(k);
            }
            let want: Vec<u64> = {
                let mut v: Vec<u64> = by_cell.values().copied().collect();
                v.sort_unstable();
                v
            };
            proptest::prop_assert_eq!(rest, want);
            proptest::prop_assert!(heap.pos.iter().all(|&p| p == NONE));
        }
    }
}
