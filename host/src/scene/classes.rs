//! The class list (`scenes/classes.toml`): names, goal groups, colours, size ranges.

use std::collections::HashMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

use super::error::{read, SceneError};

/// Index of a class in the class list; the semantic channel of that class.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct ClassId(pub u16);

impl ClassId {
    pub fn index(self) -> usize {
        self.0 as usize
    }
    /// The value label images store for this class (0 means "no class").
    pub fn label(self) -> u16 {
        self.0 + 1
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Group {
    /// A goal class of SemExp's ObjectNav set.
    Big,
    /// A goal class of the small-object paper.
    Small,
    /// Furniture that is never a goal.
    Context,
}

impl Group {
    pub fn name(self) -> &'static str {
        match self {
            Group::Big => "big",
            Group::Small => "small",
            Group::Context => "context",
        }
    }
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClassDef {
    pub name: String,
    pub group: Group,
    pub color: [u8; 3],
    pub size_min: [f64; 3],
    pub size_max: [f64; 3],
    /// Small objects may stand on this class's top face.
    #[serde(default)]
    pub receptacle: bool,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StructureColors {
    pub wall: [u8; 3],
    pub floor: [u8; 3],
    pub ceiling: [u8; 3],
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ClassFile {
    structure: StructureColors,
    class: Vec<ClassDef>,
}

#[derive(Debug, Clone)]
pub struct ClassTable {
    pub classes: Vec<ClassDef>,
    pub structure: StructureColors,
    by_name: HashMap<String, ClassId>,
}

impl ClassTable {
    pub fn load(path: &Path) -> Result<Self, SceneError> {
        let text = read(path)?;
        Self::parse(path, &text)
    }

    pub fn parse(path: &Path, text: &str) -> Result<Self, SceneError> {
        let file: ClassFile =
            toml::from_str(text).map_err(|e| SceneError::from_toml(path, text, e))?;
        if file.class.len() >= u16::MAX as usize {
            return Err(SceneError::invalid(path, "too many classes"));
        }
        let mut by_name = HashMap::new();
        for (i, c) in file.class.iter().enumerate() {
            if by_name.insert(c.name.clone(), ClassId(i as u16)).is_some() {
                return Err(SceneError::invalid(
                    path,
                    format!("class `{}` is listed twice", c.name),
                ));
            }
            for k in 0..3 {
                let (lo, hi) = (c.size_min[k], c.size_max[k]);
                if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && lo <= hi) {
                    return Err(SceneError::invalid(
                        path,
                        format!(
                            "class `{}`: size_min/size_max must be positive with min <= max, got {:?} / {:?}",
                            c.name, c.size_min, c.size_max
                        ),
                    ));
                }
            }
        }
        Ok(ClassTable {
            classes: file.class,
            structure: file.structure,
            by_name,
        })
    }

    pub fn len(&self) -> usize {
        self.classes.len()
    }

    pub fn is_empty(&self) -> bool {
        self.classes.is_empty()
    }

    pub fn id(&self, name: &str) -> Option<ClassId> {
        self.by_name.get(name).copied()
    }

    pub fn get(&self, id: ClassId) -> &ClassDef {
        &self.classes[id.index()]
    }

    pub fn name(&self, id: ClassId) -> &str {
        &self.classes[id.index()].name
    }

    pub fn group(&self, id: ClassId) -> Group {
        self.classes[id.index()].group
    }

    pub fn ids(&self) -> impl Iterator<Item = ClassId> + '_ {
        (0..self.classes.len()).map(|i| ClassId(i as u16))
    }

    /// The goal classes (big and small), in class order.
    pub fn goal_classes(&self) -> impl Iterator<Item = ClassId> + '_ {
        self.ids().filter(|&c| self.group(c) != Group::Context)
    }

    pub fn in_group(&self, group: Group) -> impl Iterator<Item = ClassId> + '_ {
        self.ids().filter(move |&c| self.group(c) == group)
    }

    /// Comma-separated class names, for "unknown class" messages.
    pub fn known_names(&self) -> String {
        self.classes
            .iter()
            .map(|c| c.name.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    }
}
