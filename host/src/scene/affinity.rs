//! The object-receptacle affinity table (`scenes/affinity.toml`).

use std::collections::BTreeMap;
use std::path::Path;

use super::classes::{ClassId, ClassTable, Group};
use super::error::{read, SceneError};

/// For each small class, the receptacle classes it is placed on with their weights.
#[derive(Debug, Clone)]
pub struct AffinityTable {
    /// Indexed by small class; each entry lists (receptacle class, weight > 0).
    pub entries: BTreeMap<ClassId, Vec<(ClassId, f64)>>,
}

impl AffinityTable {
    pub fn load(path: &Path, classes: &ClassTable) -> Result<Self, SceneError> {
        let text = read(path)?;
        Self::parse(path, &text, classes)
    }

    pub fn parse(path: &Path, text: &str, classes: &ClassTable) -> Result<Self, SceneError> {
        let raw: BTreeMap<String, BTreeMap<String, f64>> =
            toml::from_str(text).map_err(|e| SceneError::from_toml(path, text, e))?;
        let mut entries = BTreeMap::new();
        for (small, recs) in raw {
            let sid = classes.id(&small).ok_or_else(|| {
                SceneError::invalid(
                    path,
                    format!(
                        "table `[{small}]` names an unknown class; known classes: {}",
                        classes.known_names()
                    ),
                )
            })?;
            if classes.group(sid) != Group::Small {
                return Err(SceneError::invalid(
                    path,
                    format!(
                        "table `[{small}]`: affinities are given for small goal classes, `{small}` is {}",
                        classes.group(sid).name()
                    ),
                ));
            }
            let mut list = Vec::new();
            for (rec, w) in recs {
                let rid = classes.id(&rec).ok_or_else(|| {
                    SceneError::invalid(
                        path,
                        format!(
                            "`{small}.{rec}` names an unknown class; known classes: {}",
                            classes.known_names()
                        ),
                    )
                })?;
                if !classes.get(rid).receptacle {
                    return Err(SceneError::invalid(
                        path,
                        format!("`{small}.{rec}`: `{rec}` is not marked `receptacle = true` in the class list"),
                    ));
                }
                if !(w.is_finite() && w > 0.0) {
                    return Err(SceneError::invalid(
                        path,
                        format!("`{small}.{rec}`: weight must be a positive number, got {w}"),
                    ));
                }
                list.push((rid, w));
            }
            entries.insert(sid, list);
        }
        for c in classes.in_group(Group::Small) {
            if !entries.contains_key(&c) {
                return Err(SceneError::invalid(
                    path,
                    format!("small class `{}` has no affinity table", classes.name(c)),
                ));
            }
        }
        Ok(AffinityTable { entries })
    }

    pub fn receptacles(&self, small: ClassId) -> &[(ClassId, f64)] {
        self.entries.get(&small).map_or(&[], |v| v.as_slice())
    }
}
