//! The commonsense object-on-receptacle prior: counted over the houses of a split
//! (never the test split) into a [`CommonsensePrior`] (format and estimator:
//! [`nav_common::prior`]), which the `commonsense_mapper` plugin reads.
//! `navlab prior fit` (host/src/commands/prior.rs) writes it.

use std::collections::BTreeMap;

use anyhow::{bail, Context, Result};
use nav_common::prior::{estimate, CommonsensePrior, PriorPair, ALPHA, BETA, PRIOR_FORMAT};
use sha2::{Digest, Sha256};

use crate::scene::{ClassTable, Group, House, Split};
use crate::world::SceneLibrary;

/// The message `fit` (and the command) refuse the test split with.
pub const TEST_REFUSED: &str = "the test houses are never used for fitting (the prior would \
     have seen the houses it is evaluated on); use --split train";

/// n_R and k_{g,R} over `houses`: for every receptacle class R (in class order),
/// its instance count, and for every small goal class g, the instances of R on
/// which at least one g stands.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Counts {
    /// Receptacle class name → n_R.
    pub receptacles: BTreeMap<String, u32>,
    /// (goal class, receptacle class) → k_{g,R}.
    pub holding: BTreeMap<(String, String), u32>,
}

/// Counts the receptacles and what stands on them in `houses` (parsed by
/// [`House::load`], so every `on` names an object of its house).
pub fn count(houses: &[House], classes: &ClassTable) -> Counts {
    let is_receptacle = |class: &str| classes.id(class).is_some_and(|c| classes.get(c).receptacle);
    let is_small = |class: &str| {
        classes
            .id(class)
            .is_some_and(|c| classes.group(c) == Group::Small)
    };
    let mut receptacles = BTreeMap::new();
    let mut holding = BTreeMap::new();
    for h in houses {
        // (receptacle object, goal class) pairs: a receptacle counts once per class.
        let mut held: BTreeMap<(&str, &str), ()> = BTreeMap::new();
        for o in &h.objects {
            if is_receptacle(&o.class) {
                *receptacles.entry(o.class.clone()).or_insert(0) += 1;
            }
            if let (true, Some(on)) = (is_small(&o.class), o.on.as_deref()) {
                held.insert((on, o.class.as_str()), ());
            }
        }
        for (on, goal) in held.into_keys() {
            let Some(r) = h.objects.iter().find(|o| o.id == on) else {
                continue;
            };
            if is_receptacle(&r.class) {
                *holding
                    .entry((goal.to_string(), r.class.clone()))
                    .or_insert(0) += 1;
            }
        }
    }
    Counts {
        receptacles,
        holding,
    }
}

/// The prior of `counts`: one pair per small goal class and receptacle class with
/// at least one instance, in class order.
pub fn estimate_prior(counts: &Counts, classes: &ClassTable) -> Vec<PriorPair> {
    let mut out = Vec::new();
    for g in classes.in_group(Group::Small) {
        let goal = classes.name(g);
        for r in classes.ids().filter(|&r| classes.get(r).receptacle) {
            let rec = classes.name(r);
            let n = counts.receptacles.get(rec).copied().unwrap_or(0);
            if n == 0 {
                continue;
            }
            let k = counts
                .holding
                .get(&(goal.to_string(), rec.to_string()))
                .copied()
                .unwrap_or(0);
            out.push(PriorPair {
                goal: goal.to_string(),
                receptacle: rec.to_string(),
                receptacles: n,
                holding: k,
                p: estimate(k, n, ALPHA, BETA),
            });
        }
    }
    out
}

/// Fits the prior on every house of `split` in the library (refusing the test
/// split).
pub fn fit(lib: &SceneLibrary, split: Split) -> Result<CommonsensePrior> {
    if split == Split::Test {
        bail!("--split test: {TEST_REFUSED}");
    }
    let mut names = Vec::new();
    let mut houses = Vec::new();
    let mut hash = Sha256::new();
    for name in lib.names() {
        let path = lib.path_of(name)?;
        let bytes = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
        let house = House::load(path, &lib.classes)?;
        if house.split != split {
            continue;
        }
        hash.update(name.as_bytes());
        hash.update([0]);
        hash.update(&bytes);
        hash.update([0]);
        names.push(name.to_string());
        houses.push(house);
    }
    if houses.is_empty() {
        bail!(
            "no house of split `{}` in {}",
            split.name(),
            lib.root.display()
        );
    }
    let counts = count(&houses, &lib.classes);
    Ok(CommonsensePrior {
        format: PRIOR_FORMAT,
        split: split.name().to_string(),
        houses: names,
        houses_sha256: hash.finalize().iter().map(|b| format!("{b:02x}")).collect(),
        classes: lib
            .classes
            .ids()
            .map(|c| lib.classes.name(c).to_string())
            .collect(),
        alpha: ALPHA,
        beta: BETA,
        pairs: estimate_prior(&counts, &lib.classes),
    })
}

/// The file text of a prior: a header comment, then the TOML.
pub fn to_file_text(prior: &CommonsensePrior) -> String {
    format!(
        "# The commonsense object-on-receptacle prior, written by `navlab prior fit --split {}`.\n\
         # p = (holding + alpha) / (receptacles + alpha + beta): the Beta(alpha, beta) posterior\n\
         # mean of the rate at which a receptacle of the class holds the goal class\n\
         # (crates/nav_common/src/prior.rs). Do not edit: refit.\n\n{}",
        prior.split,
        toml::to_string(prior).expect("a prior always serialises")
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::{Path, PathBuf};

    /// One 6 m × 4 m room: two dining tables, one kitchen counter; mugs 0 and 1 on
    /// table 0, mug 2 on the counter, a bowl on table 1.
    pub(crate) const FIXTURE: &str = r#"
name = "prior_fixture"
split = "train"

[[room]]
id = "kitchen_0"
type = "kitchen"
outline = [[0.0, 0.0], [6.0, 0.0], [6.0, 4.0], [0.0, 4.0]]

[[wall]]
from = [0.0, 0.0]
to = [6.0, 0.0]
[[wall]]
from = [6.0, 0.0]
to = [6.0, 4.0]
[[wall]]
from = [6.0, 4.0]
to = [0.0, 4.0]
[[wall]]
from = [0.0, 4.0]
to = [0.0, 0.0]

[[object]]
id = "table_0"
class = "dining_table"
size = [1.4, 0.9, 0.76]
position = [1.5, 1.0, 0.0]
[[object]]
id = "table_1"
class = "dining_table"
size = [1.4, 0.9, 0.76]
position = [4.5, 1.0, 0.0]
[[object]]
id = "counter_0"
class = "kitchen_counter"
size = [1.6, 0.6, 0.9]
position = [3.0, 3.5, 0.0]

[[object]]
id = "mug_0"
class = "mug"
size = [0.09, 0.09, 0.1]
position = [1.2, 1.0, 0.76]
on = "table_0"
[[object]]
id = "mug_1"
class = "mug"
size = [0.09, 0.09, 0.1]
position = [1.8, 1.0, 0.76]
on = "table_0"
[[object]]
id = "mug_2"
class = "mug"
size = [0.09, 0.09, 0.1]
position = [3.0, 3.5, 0.9]
on = "counter_0"
[[object]]
id = "bowl_0"
class = "bowl"
size = [0.16, 0.16, 0.07]
position = [4.5, 1.0, 0.76]
on = "table_1"
"#;

    fn workspace_scenes() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes")
    }

    /// A scenes folder with the workspace's class list and tables and the fixture
    /// as its only training house, plus a test house that must not be counted.
    pub(crate) fn fixture_scenes(tag: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("navlab-prior-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("train")).unwrap();
        std::fs::create_dir_all(dir.join("test")).unwrap();
        for f in ["classes.toml", "affinity.toml", "detector.toml"] {
            std::fs::copy(workspace_scenes().join(f), dir.join(f)).unwrap();
        }
        std::fs::write(dir.join("train/prior_fixture.toml"), FIXTURE).unwrap();
        let test = FIXTURE
            .replace("name = \"prior_fixture\"", "name = \"prior_test\"")
            .replace("split = \"train\"", "split = \"test\"");
        std::fs::write(dir.join("test/prior_test.toml"), test).unwrap();
        dir
    }

    #[test]
    fn the_fixture_house_counted_by_hand() {
        let dir = fixture_scenes("fit");
        let lib = SceneLibrary::open(&dir).unwrap();
        let prior = fit(&lib, Split::Train).unwrap();
        assert_eq!(prior.houses, ["prior_fixture"]);
        assert_eq!(prior.split, "train");
        assert_eq!(prior.classes.len(), lib.classes.len());
        let pair = |g: &str, r: &str| {
            prior
                .pairs
                .iter()
                .find(|q| q.goal == g && q.receptacle == r)
                .map(|q| (q.receptacles, q.holding, q.p))
        };
        // n(dining_table) = 2, n(kitchen_counter) = 1.
        // mug: table_0 holds two mugs but counts once → k = 1 of 2 tables:
        // (1 + ½) / (2 + 1) = ½; the counter holds mug_2 → (1 + ½) / (1 + 1) = ¾.
        assert_eq!(pair("mug", "dining_table"), Some((2, 1, 0.5)));
        assert_eq!(pair("mug", "kitchen_counter"), Some((1, 1, 0.75)));
        // bowl: on table_1 only → ½ on tables, (0 + ½) / 2 = ¼ on the counter.
        assert_eq!(pair("bowl", "dining_table"), Some((2, 1, 0.5)));
        assert_eq!(pair("bowl", "kitchen_counter"), Some((1, 0, 0.25)));
        // A small class never placed: (0 + ½) / 3 on tables.
        assert_eq!(pair("book", "dining_table"), Some((2, 0, 0.5 / 3.0)));
        // Receptacle classes absent from the house have no entry; big goals none.
        assert_eq!(pair("mug", "desk"), None);
        assert!(prior.pairs.iter().all(|q| q.goal != "chair"));
        // Small classes × the 2 receptacle classes present.
        let small = lib.classes.in_group(Group::Small).count();
        assert_eq!(prior.pairs.len(), small * 2);
        // The file text parses back to the same prior.
        let back = CommonsensePrior::parse(&to_file_text(&prior)).unwrap();
        assert_eq!(back, prior);
        // The hash changes with the houses' bytes.
        std::fs::write(
            dir.join("train/prior_fixture.toml"),
            format!("{FIXTURE}\n# edited\n"),
        )
        .unwrap();
        let again = fit(&SceneLibrary::open(&dir).unwrap(), Split::Train).unwrap();
        assert_ne!(again.houses_sha256, prior.houses_sha256);
        assert_eq!(again.pairs, prior.pairs);
    }

    #[test]
    fn the_test_split_is_refused() {
        let dir = fixture_scenes("refused");
        let lib = SceneLibrary::open(&dir).unwrap();
        let e = fit(&lib, Split::Test).unwrap_err().to_string();
        assert!(
            e.contains("--split test") && e.contains("never used for fitting"),
            "{e}"
        );
    }

    /// The shipped `scenes/prior.toml` is what `navlab prior fit --split train`
    /// gives on the checked-in houses (regenerate it with that command).
    #[test]
    fn the_shipped_prior_is_reproduced() {
        let lib = SceneLibrary::open(&workspace_scenes()).unwrap();
        let fitted = fit(&lib, Split::Train).unwrap();
        let shipped = std::fs::read_to_string(workspace_scenes().join("prior.toml")).unwrap();
        assert_eq!(
            CommonsensePrior::parse(&shipped).unwrap(),
            fitted,
            "scenes/prior.toml is stale: run `navlab prior fit --split train --out scenes/prior.toml`"
        );
    }
}
