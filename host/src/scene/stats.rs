//! Per-house summaries: rooms by type, objects by goal group and class, floor and free
//! area. What `navlab scenes list` prints and `scenes/README.md` tabulates.

use std::collections::BTreeMap;
use std::fmt;

use super::classes::{ClassTable, Group};
use super::house::{polygon_area, House, RoomKind, Split};
use super::traversability::Traversability;

#[derive(Debug, Clone, PartialEq)]
pub struct HouseStats {
    pub name: String,
    pub split: Split,
    pub seed: Option<u64>,
    pub rooms: usize,
    pub rooms_by_type: BTreeMap<RoomKind, usize>,
    /// Object counts of the big, small and context groups.
    pub big: usize,
    pub small: usize,
    pub context: usize,
    /// Object count per class, in class-list order, classes with no instance left out.
    pub by_class: Vec<(String, usize)>,
    /// Where the agent's centre may be, m².
    pub free_area: f64,
    /// Sum of the room outlines, m².
    pub total_area: f64,
}

impl HouseStats {
    /// Summarises a house that passed `House::load` (object classes are known).
    pub fn of(house: &House, classes: &ClassTable, trav: &Traversability) -> Self {
        let mut rooms_by_type = BTreeMap::new();
        for r in &house.rooms {
            *rooms_by_type.entry(r.kind).or_insert(0) += 1;
        }
        let mut per_class = vec![0usize; classes.len()];
        let (mut big, mut small, mut context) = (0, 0, 0);
        for c in house.object_classes(classes) {
            per_class[c.index()] += 1;
            match classes.group(c) {
                Group::Big => big += 1,
                Group::Small => small += 1,
                Group::Context => context += 1,
            }
        }
        HouseStats {
            name: house.name.clone(),
            split: house.split,
            seed: house.seed,
            rooms: house.rooms.len(),
            rooms_by_type,
            big,
            small,
            context,
            by_class: classes
                .ids()
                .filter(|c| per_class[c.index()] > 0)
                .map(|c| (classes.name(c).to_string(), per_class[c.index()]))
                .collect(),
            free_area: trav.free_area(),
            total_area: house
                .rooms
                .iter()
                .map(|r| polygon_area(&r.outline).abs())
                .sum(),
        }
    }

    pub fn objects(&self) -> usize {
        self.big + self.small + self.context
    }

    /// Instances of `class` (0 if none).
    pub fn count(&self, class: &str) -> usize {
        self.by_class
            .iter()
            .find(|(c, _)| c == class)
            .map_or(0, |&(_, n)| n)
    }

    /// A Markdown table of several houses: one row per house, one column per room
    /// type and per goal class (context furniture summed in one column).
    pub fn markdown_table(stats: &[HouseStats], classes: &ClassTable) -> String {
        let kinds: Vec<RoomKind> = {
            let mut k: Vec<RoomKind> = stats
                .iter()
                .flat_map(|s| s.rooms_by_type.keys().copied())
                .collect();
            k.sort();
            k.dedup();
            k
        };
        let goals: Vec<&str> = classes.goal_classes().map(|c| classes.name(c)).collect();
        let mut head = vec![
            "house".to_string(),
            "split".into(),
            "seed".into(),
            "rooms".into(),
        ];
        head.extend(kinds.iter().map(|k| k.name().to_string()));
        head.extend(["area m²".into(), "free m²".into()]);
        head.extend(goals.iter().map(|g| g.to_string()));
        head.push("context".into());
        let mut out = format!("| {} |\n", head.join(" | "));
        out += &format!(
            "|{}\n",
            head.iter()
                .enumerate()
                .map(|(i, _)| if i < 2 { "---|" } else { "---:|" })
                .collect::<String>()
        );
        for s in stats {
            let mut row = vec![
                s.name.clone(),
                s.split.name().into(),
                s.seed.map_or("-".into(), |v| v.to_string()),
                s.rooms.to_string(),
            ];
            row.extend(
                kinds
                    .iter()
                    .map(|k| s.rooms_by_type.get(k).copied().unwrap_or(0).to_string()),
            );
            row.push(format!("{:.1}", s.total_area));
            row.push(format!("{:.1}", s.free_area));
            row.extend(goals.iter().map(|g| s.count(g).to_string()));
            row.push(s.context.to_string());
            out += &format!("| {} |\n", row.join(" | "));
        }
        out
    }
}

impl fmt::Display for HouseStats {
    /// One line: `train_00 (train): 10 rooms, 152.3 m² (98.1 m² free), 96 objects
    /// (14 big, 27 small, 55 context)`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} ({}): {} rooms, {:.1} m² ({:.1} m² free), {} objects ({} big, {} small, {} context)",
            self.name,
            self.split.name(),
            self.rooms,
            self.total_area,
            self.free_area,
            self.objects(),
            self.big,
            self.small,
            self.context
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Solids;
    use std::path::Path;

    #[test]
    fn counts_the_fixture() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
        let classes = ClassTable::load(&root.join("scenes/classes.toml")).unwrap();
        let house = House::load(&root.join("tests/fixtures/two_rooms.toml"), &classes).unwrap();
        let solids = Solids::build(&house, &classes);
        let trav = Traversability::build(&house, &solids);
        let s = HouseStats::of(&house, &classes, &trav);
        assert_eq!(s.rooms, 2);
        assert_eq!(s.rooms_by_type[&RoomKind::Kitchen], 1);
        assert_eq!((s.big, s.small, s.context), (1, 1, 1));
        assert_eq!(s.count("mug"), 1);
        assert_eq!(s.count("bed"), 0);
        assert!((s.total_area - 32.0).abs() < 1e-9);
        // Two 4 m rooms minus the agent's clearance from the walls and the table.
        assert!(s.free_area > 20.0 && s.free_area < 32.0, "{}", s.free_area);
        let table = HouseStats::markdown_table(std::slice::from_ref(&s), &classes);
        assert!(
            table
                .lines()
                .nth(2)
                .unwrap()
                .starts_with("| two_rooms | other | - | 2 |"),
            "{table}"
        );
        assert!(
            s.to_string()
                .starts_with("two_rooms (other): 2 rooms, 32.0 m²"),
            "{s}"
        );
    }
}
