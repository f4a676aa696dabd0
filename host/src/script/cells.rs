//! [`Cells`]: a region's cells as a script sees them (`region.cells`).
//!
//! A region of a belief channel can hold thousands of cells, and a goal policy
//! copies regions freely: into a candidate list, out of a function, through a
//! `for` loop. As an rhai array of `[i, j]` arrays every such copy was a deep one
//! (an allocation per cell), and `belief_search.rhai`'s copies cost more than its
//! geodesic queries. A `Cells` value is an immutable, shared list: a copy is a
//! reference count. It reads like the array it replaces — `len()`, `is_empty()`,
//! `c[k]` (an `[i, j]` array; a negative `k` counts from the end), `for cell in c`,
//! `[i, j] in c`, `==` with another list or an array of pairs, `+` with an array —
//! and `to_array()` gives a real array for anything else; `go_to`, `distance_to`
//! and `seen_within` take it as it is.
//!
//! rhai's data-size limits count a custom type as nothing, so the lists a script
//! holds are counted here instead ([`CellCount`], one per episode): making a list
//! fails once the lists alive — kept in variables, returned, remembered — would
//! hold more cells than the sandbox's array limit, which is what the arrays they
//! replaced were held to.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;

use rhai::{Array, Dynamic, Engine, EvalAltResult, Position};

/// The cells of the [`Cells`] lists alive in one episode's script.
#[derive(Debug, Default)]
pub struct CellCount(AtomicUsize);

impl CellCount {
    /// Cells held now.
    pub fn held(&self) -> usize {
        self.0.load(Ordering::Relaxed)
    }
}

/// A list's cells and the count they are part of (given back when the last copy
/// of the list is dropped).
#[derive(Debug)]
struct Held {
    cells: Box<[[u32; 2]]>,
    count: Arc<CellCount>,
}

impl Drop for Held {
    fn drop(&mut self) {
        self.count.0.fetch_sub(self.cells.len(), Ordering::Relaxed);
    }
}

/// An immutable list of map cells `[i, j]`.
#[derive(Debug, Clone)]
pub struct Cells(Arc<Held>);

impl Cells {
    /// The cells of row-major indices of a `width`-wide map, in their order,
    /// counted in `count`; an error if the lists alive would then hold more than
    /// `max` cells.
    pub fn from_indices(
        indices: &[u32],
        width: u32,
        count: &Arc<CellCount>,
        max: usize,
    ) -> Result<Cells, String> {
        let n = indices.len();
        let held = count.0.fetch_add(n, Ordering::Relaxed) + n;
        if held > max {
            count.0.fetch_sub(n, Ordering::Relaxed);
            return Err(format!(
                "the script would hold {held} region cells at once, more than the sandbox's \
                 limit of {max} (regions kept in variables or in memory count until dropped)"
            ));
        }
        let cells = indices.iter().map(|&k| [k % width, k / width]).collect();
        Ok(Cells(Arc::new(Held {
            cells,
            count: count.clone(),
        })))
    }

    pub fn as_slice(&self) -> &[[u32; 2]] {
        &self.0.cells
    }

    fn get(&self, k: i64) -> Result<Array, Box<EvalAltResult>> {
        let n = self.0.cells.len();
        // As rhai indexes arrays: a negative index counts from the end.
        let at = if k < 0 {
            n.checked_sub(k.unsigned_abs() as usize)
        } else {
            Some(k as usize).filter(|&k| k < n)
        };
        match at {
            Some(at) => Ok(pair(self.0.cells[at])),
            None => Err(EvalAltResult::ErrorArrayBounds(n, k, Position::NONE).into()),
        }
    }

    fn contains(&self, cell: &Dynamic) -> bool {
        cell_value_of(cell).is_some_and(|c| self.as_slice().contains(&c))
    }

    fn to_array(&self) -> Array {
        self.as_slice()
            .iter()
            .map(|&c| Dynamic::from_array(pair(c)))
            .collect()
    }

    /// Whether `a` is an array of the same cells in the same order.
    fn equals_array(&self, a: &Array) -> bool {
        a.len() == self.as_slice().len()
            && a.iter()
                .zip(self.as_slice())
                .all(|(d, &c)| cell_value_of(d) == Some(c))
    }

    fn text(&self) -> String {
        format!("{:?}", self.as_slice())
    }
}

impl PartialEq for Cells {
    fn eq(&self, other: &Cells) -> bool {
        Arc::ptr_eq(&self.0, &other.0) || self.as_slice() == other.as_slice()
    }
}

/// `[i, j]` as a script's array.
pub(super) fn pair(c: [u32; 2]) -> Array {
    vec![
        Dynamic::from_int(c[0] as i64),
        Dynamic::from_int(c[1] as i64),
    ]
}

/// A script's value `[i, j]` (two integers ≥ 0) as a cell, or `None`.
pub(super) fn cell_value_of(d: &Dynamic) -> Option<[u32; 2]> {
    d.read_lock::<Array>().and_then(|a| cell_of(&a))
}

/// `[i, j]` (two integers ≥ 0) as a cell, or `None`.
fn cell_of(a: &Array) -> Option<[u32; 2]> {
    let [i, j] = a.as_slice() else {
        return None;
    };
    let (i, j) = (i.as_int().ok()?, j.as_int().ok()?);
    let ok = |v: i64| (0..=u32::MAX as i64).contains(&v);
    (ok(i) && ok(j)).then_some([i as u32, j as u32])
}

/// Iterates a [`Cells`] as `[i, j]` arrays (what `for cell in region.cells` sees).
pub struct CellsIter {
    cells: Cells,
    next: usize,
}

impl Iterator for CellsIter {
    type Item = Array;

    fn next(&mut self) -> Option<Array> {
        let c = *self.cells.as_slice().get(self.next)?;
        self.next += 1;
        Some(pair(c))
    }
}

impl IntoIterator for Cells {
    type Item = Array;
    type IntoIter = CellsIter;

    fn into_iter(self) -> CellsIter {
        CellsIter {
            cells: self,
            next: 0,
        }
    }
}

/// Registers `Cells` and what a script can do with one. docs/policies.md documents
/// each name (`docs_check` holds its table to this function) and the operators.
pub fn register(engine: &mut Engine) {
    engine
        .register_type_with_name::<Cells>("Cells")
        .register_iterator::<Cells>()
        .register_indexer_get(|c: &mut Cells, k: i64| c.get(k))
        .register_fn("len", |c: &mut Cells| c.as_slice().len() as i64)
        .register_get("len", |c: &mut Cells| c.as_slice().len() as i64)
        .register_fn("is_empty", |c: &mut Cells| c.as_slice().is_empty())
        .register_get("is_empty", |c: &mut Cells| c.as_slice().is_empty())
        .register_fn("contains", |c: &mut Cells, cell: Dynamic| c.contains(&cell))
        .register_fn("to_array", |c: &mut Cells| c.to_array())
        // As an array of pairs prints, in `print`, `${…}` and `debug` alike (a
        // region map prints its values with `to_debug`).
        .register_fn("to_string", |c: &mut Cells| c.text())
        .register_fn("to_debug", |c: &mut Cells| c.text())
        // Operators: rhai lets a registered function answer before its built-in
        // fallback (which would say `false` for any two types that differ).
        .register_fn("==", |a: &mut Cells, b: Cells| *a == b)
        .register_fn("!=", |a: &mut Cells, b: Cells| *a != b)
        .register_fn("==", |a: &mut Cells, b: Array| a.equals_array(&b))
        .register_fn("!=", |a: &mut Cells, b: Array| !a.equals_array(&b))
        .register_fn("==", |a: &mut Array, b: Cells| b.equals_array(a))
        .register_fn("!=", |a: &mut Array, b: Cells| !b.equals_array(a))
        .register_fn("+", |a: &mut Cells, b: Cells| {
            let mut out = a.to_array();
            out.extend(b.to_array());
            out
        })
        .register_fn("+", |a: &mut Cells, b: Array| {
            let mut out = a.to_array();
            out.extend(b);
            out
        })
        .register_fn("+", |a: &mut Array, b: Cells| {
            let mut out = a.clone();
            out.extend(b.to_array());
            out
        });
}

#[cfg(test)]
mod tests {
    use super::*;

    const MAX: usize = 1_000;

    fn eval<T: Clone + Send + Sync + 'static>(src: &str) -> Result<T, Box<EvalAltResult>> {
        let mut engine = Engine::new();
        register(&mut engine);
        let count = Arc::new(CellCount::default());
        let mut scope = rhai::Scope::new();
        scope.push(
            "c",
            Cells::from_indices(&[12, 3, 25], 10, &count, MAX).unwrap(),
        );
        scope.push(
            "d",
            Cells::from_indices(&[12, 3, 25], 10, &count, MAX).unwrap(),
        );
        engine.eval_with_scope::<T>(&mut scope, src)
    }

    #[test]
    fn reads_like_the_array_of_pairs_it_stands_for() {
        assert_eq!(eval::<i64>("c.len()").unwrap(), 3);
        assert_eq!(eval::<i64>("c.len").unwrap(), 3);
        assert!(!eval::<bool>("c.is_empty()").unwrap());
        assert_eq!(
            eval::<String>("`${c[0]} ${c[2]} ${c[-1]} ${c[-3]}`").unwrap(),
            "[2, 1] [5, 2] [5, 2] [2, 1]"
        );
        let walked = eval::<String>("let s = \"\"; for p in c { s += `${p[0]},${p[1]};` } s");
        assert_eq!(walked.unwrap(), "2,1;3,0;5,2;");
        assert!(eval::<bool>("[3, 0] in c").unwrap());
        assert!(!eval::<bool>("[0, 3] in c || [1] in c || [\"a\", 0] in c || 5 in c").unwrap());
        assert!(eval::<bool>("c.to_array() == [[2, 1], [3, 0], [5, 2]]").unwrap());
        assert_eq!(
            eval::<String>("`${c}`").unwrap(),
            "[[2, 1], [3, 0], [5, 2]]"
        );
        assert_eq!(
            eval::<String>("let r = #{cells: c}; `${r}`").unwrap(),
            "#{\"cells\": [[2, 1], [3, 0], [5, 2]]}"
        );
        assert_eq!(eval::<String>("type_of(c)").unwrap(), "Cells");
    }

    #[test]
    fn compares_and_joins_like_the_array() {
        for (src, want) in [
            ("c == d", true),
            ("c != d", false),
            ("c == [[2, 1], [3, 0], [5, 2]]", true),
            ("[[2, 1], [3, 0], [5, 2]] == c", true),
            ("c == [[2, 1], [3, 0]]", false),
            ("c != [[2, 1], [3, 0], [5, 3]]", true),
            ("[[2, 1], [3, 0], [5, 2], 7] != c", true),
            // Regions (maps) compare their values with `==`, so they compare too.
            ("#{cells: c, x: 1} == #{cells: d, x: 1}", true),
            ("#{cells: c} in [#{cells: d}]", true),
        ] {
            assert_eq!(eval::<bool>(src).unwrap(), want, "{src}");
        }
        assert_eq!(eval::<i64>("(c + [[0, 0]]).len()").unwrap(), 4);
        assert_eq!(eval::<i64>("([[0, 0]] + c).len()").unwrap(), 4);
        assert!(eval::<bool>("c + d == [[2, 1], [3, 0], [5, 2], [2, 1], [3, 0], [5, 2]]").unwrap());
    }

    #[test]
    fn a_copy_shares_the_list_and_nothing_changes_it() {
        let count = Arc::new(CellCount::default());
        let a = Cells::from_indices(&[1, 2], 10, &count, MAX).unwrap();
        let b = a.clone();
        assert!(Arc::ptr_eq(&a.0, &b.0));
        // No method writes: an index assignment or a push is an error.
        assert!(eval::<()>("c[0] = [0, 0];").is_err());
        assert!(eval::<()>("c.push([0, 0]);").is_err());
        let to = eval::<Array>("let a = c.to_array(); a.push([9, 9]); a").unwrap();
        assert_eq!(to.len(), 4);
        assert_eq!(
            eval::<i64>("let a = c.to_array(); a.push([9, 9]); c.len()").unwrap(),
            3
        );
    }

    #[test]
    fn an_index_out_of_range_is_an_error_that_says_so() {
        for k in ["3", "-4", "9223372036854775807", "-9223372036854775807 - 1"] {
            let e = eval::<Array>(&format!("c[{k}]")).unwrap_err();
            assert!(
                matches!(*e, EvalAltResult::ErrorArrayBounds(3, ..)),
                "c[{k}]: {e}"
            );
        }
    }

    /// The count is what the lists alive hold: a list that would pass the limit is
    /// refused, and dropping lists gives their cells back.
    #[test]
    fn the_lists_alive_are_held_to_the_limit() {
        let count = Arc::new(CellCount::default());
        let a = Cells::from_indices(&[0; 600], 10, &count, MAX).unwrap();
        let copy = a.clone();
        assert_eq!(count.held(), 600, "a copy holds nothing more");
        let e = Cells::from_indices(&[0; 401], 10, &count, MAX).unwrap_err();
        assert!(
            e.contains("hold 1001 region cells") && e.contains("limit of 1000"),
            "{e}"
        );
        assert_eq!(count.held(), 600, "a refused list holds nothing");
        let b = Cells::from_indices(&[0; 400], 10, &count, MAX).unwrap();
        assert_eq!(count.held(), 1000);
        drop(a);
        assert_eq!(count.held(), 1000, "its copy is alive");
        drop(copy);
        drop(b);
        assert_eq!(count.held(), 0);
    }
}
