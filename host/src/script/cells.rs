//! [`Cells`]: a region's cells as a script sees them (`region.cells`).
//!
//! A region of a belief channel can hold thousands of cells, and a goal policy
//! copies regions freely: into a candidate list, out of a function, through a
//! `for` loop. As an rhai array of `[i, j]` arrays every such copy was a deep one
//! (an allocation per cell), and `belief_search.rhai`'s copies cost more than its
//! geodesic queries. A `Cells` value is an immutable, shared list: a copy is a
//! reference count. It reads like the array it replaces — `len()`, `is_empty()`,
//! `c[k]` (an `[i, j]` array; a negative `k` counts from the end), `for cell in c`,
//! `[i, j] in c` — and `to_array()` gives a real array for anything else; `go_to`,
//! `distance_to` and `seen_within` take it as it is.

use std::sync::Arc;

use rhai::{Array, Dynamic, Engine, EvalAltResult, Position};

/// An immutable list of map cells `[i, j]`.
#[derive(Debug, Clone)]
pub struct Cells(Arc<[[u32; 2]]>);

impl Cells {
    /// The cells of row-major indices of a `width`-wide map, in their order.
    pub fn from_indices(indices: &[u32], width: u32) -> Cells {
        Cells(indices.iter().map(|&k| [k % width, k / width]).collect())
    }

    pub fn as_slice(&self) -> &[[u32; 2]] {
        &self.0
    }

    fn get(&self, k: i64) -> Result<Array, Box<EvalAltResult>> {
        let n = self.0.len() as i64;
        let at = if k < 0 { n + k } else { k };
        if (0..n).contains(&at) {
            Ok(pair(self.0[at as usize]))
        } else {
            Err(EvalAltResult::ErrorArrayBounds(self.0.len(), k, Position::NONE).into())
        }
    }

    fn contains(&self, cell: &Array) -> bool {
        cell_of(cell).is_some_and(|c| self.0.contains(&c))
    }

    fn to_array(&self) -> Array {
        self.0
            .iter()
            .map(|&c| Dynamic::from_array(pair(c)))
            .collect()
    }
}

/// `[i, j]` as a script's array.
fn pair(c: [u32; 2]) -> Array {
    vec![
        Dynamic::from_int(c[0] as i64),
        Dynamic::from_int(c[1] as i64),
    ]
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
        let c = *self.cells.0.get(self.next)?;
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

/// Registers `Cells` and what a script can do with one (each name is documented in
/// docs/policies.md, which `docs_check` holds to this function).
pub fn register(engine: &mut Engine) {
    engine
        .register_type_with_name::<Cells>("Cells")
        .register_iterator::<Cells>()
        .register_indexer_get(|c: &mut Cells, k: i64| c.get(k))
        .register_fn("len", |c: &mut Cells| c.0.len() as i64)
        .register_get("len", |c: &mut Cells| c.0.len() as i64)
        .register_fn("is_empty", |c: &mut Cells| c.0.is_empty())
        .register_get("is_empty", |c: &mut Cells| c.0.is_empty())
        .register_fn("contains", |c: &mut Cells, cell: Array| c.contains(&cell))
        .register_fn("to_array", |c: &mut Cells| c.to_array())
        .register_fn("to_string", |c: &mut Cells| format!("{:?}", c.0))
        .register_fn("to_debug", |c: &mut Cells| format!("Cells({:?})", c.0));
}

#[cfg(test)]
mod tests {
    use super::*;

    fn eval<T: Clone + Send + Sync + 'static>(src: &str) -> Result<T, Box<EvalAltResult>> {
        let mut engine = Engine::new();
        register(&mut engine);
        let mut scope = rhai::Scope::new();
        scope.push("c", Cells::from_indices(&[12, 3, 25], 10));
        engine.eval_with_scope::<T>(&mut scope, src)
    }

    #[test]
    fn reads_like_the_array_of_pairs_it_stands_for() {
        assert_eq!(eval::<i64>("c.len()").unwrap(), 3);
        assert_eq!(eval::<i64>("c.len").unwrap(), 3);
        assert!(!eval::<bool>("c.is_empty()").unwrap());
        assert_eq!(
            eval::<String>("`${c[0]} ${c[2]} ${c[-1]}`").unwrap(),
            "[2, 1] [5, 2] [5, 2]"
        );
        let walked = eval::<String>("let s = \"\"; for p in c { s += `${p[0]},${p[1]};` } s");
        assert_eq!(walked.unwrap(), "2,1;3,0;5,2;");
        assert!(eval::<bool>("[3, 0] in c").unwrap());
        assert!(!eval::<bool>("[0, 3] in c || [1] in c || [\"a\", 0] in c").unwrap());
        assert!(eval::<bool>("c.to_array() == [[2, 1], [3, 0], [5, 2]]").unwrap());
        assert_eq!(
            eval::<String>("`${c}`").unwrap(),
            "[[2, 1], [3, 0], [5, 2]]"
        );
        assert_eq!(eval::<String>("type_of(c)").unwrap(), "Cells");
    }

    #[test]
    fn a_copy_shares_the_list_and_nothing_changes_it() {
        let a = Cells::from_indices(&[1, 2], 10);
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
        for k in ["3", "-4"] {
            let e = eval::<Array>(&format!("c[{k}]")).unwrap_err();
            assert!(
                matches!(*e, EvalAltResult::ErrorArrayBounds(3, ..)),
                "c[{k}]: {e}"
            );
        }
    }
}
