//! Bad scene input, one case each: every error names the file and the line/column,
//! the object id or the field, and what was expected (issue 2, "Bad input"); and
//! input too large to load, refused before any grid is allocated (issue 8).

use std::path::{Path, PathBuf};

use navlab::scene::limits::MAX_OBJECTS;
use navlab::scene::validate::MAX_LISTED_ISSUES;
use navlab::scene::{validate, validate_file, ClassTable, House, Solids, Traversability};
use navlab::sim::camera::CameraConfig;
use navlab::world::LoadedScene;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn classes() -> ClassTable {
    ClassTable::load(&root().join("scenes/classes.toml")).unwrap()
}

fn fixture() -> String {
    std::fs::read_to_string(root().join("tests/fixtures/two_rooms.toml")).unwrap()
}

/// Loads an edited copy of the fixture through the full path (parse, checks,
/// validation, ground truth) and returns the error text.
fn error_of(edit: impl Fn(&str) -> String) -> String {
    let c = classes();
    let text = edit(&fixture());
    let path = Path::new("edited.toml");
    match House::parse(path, &text, &c).and_then(|h| LoadedScene::from_house(path, h, &c)) {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn malformed_toml_names_file_line_and_column() {
    let e = error_of(|t| t.replace("size = [1.4, 0.9, 0.76]", "size = [1.4, 0.9, 0.76"));
    assert!(e.starts_with("edited.toml:"), "{e}");
    let line: usize = e.split(':').nth(1).unwrap().parse().unwrap();
    assert!(line > 30, "{e}");
}

#[test]
fn wrong_type_names_the_line_with_the_field() {
    let e = error_of(|t| t.replace("rotation = 30.0", "rotation = \"thirty\""));
    assert!(e.contains("rotation = \"thirty\""), "{e}");
}

#[test]
fn unknown_class_lists_the_known_ones() {
    let e = error_of(|t| t.replace("class = \"chair\"", "class = \"armchair\""));
    assert!(
        e.contains("`chair_0`")
            && e.contains("`armchair`")
            && e.contains("known classes: chair, couch"),
        "{e}"
    );
}

#[test]
fn unknown_field_is_rejected() {
    let e = error_of(|t| t.replace("rotation = 30.0", "rotaton = 30.0"));
    assert!(e.contains("rotaton"), "{e}");
}

#[test]
fn small_object_needs_a_receptacle() {
    let e = error_of(|t| t.replace("on = \"dining_table_0\"\n", ""));
    assert!(e.contains("`mug_0`") && e.contains("on ="), "{e}");
}

#[test]
fn overlapping_objects_are_named_by_id() {
    let e = error_of(|t| t.replace("position = [6.5, 2.5, 0.0]", "position = [2.0, 1.3, 0.0]"));
    assert!(e.contains("chair_0") && e.contains("dining_table_0"), "{e}");
}

#[test]
fn out_of_bounds_object_is_named() {
    let e = error_of(|t| t.replace("position = [6.5, 2.5, 0.0]", "position = [9.5, 2.5, 0.0]"));
    assert!(e.contains("chair_0"), "{e}");
}

#[test]
fn unreachable_goal_is_named() {
    // Close the doorway: the living room (and its chair) is cut off from the
    // kitchen, which is larger free space once the table is moved out.
    let e = error_of(|t| t.replace("doorways = [{ at = 3.0, width = 0.9 }]\n", ""));
    assert!(
        e.contains("chair_0") || e.contains("living_0") || e.contains("kitchen_0"),
        "{e}"
    );
}

const LIVING_OUTLINE: &str = "outline = [[4.0, 0.0], [8.0, 0.0], [8.0, 4.0], [4.0, 4.0]]";
const KITCHEN_OUTLINE: &str = "outline = [[0.0, 0.0], [4.0, 0.0], [4.0, 4.0], [0.0, 4.0]]";

/// The fixture with the living room stretched to `side` metres east and north.
fn stretched(side: f64) -> String {
    fixture().replace(
        LIVING_OUTLINE,
        &format!(
            "outline = [[4.0, 0.0], [{side:.1}, 0.0], [{side:.1}, {side:.1}], [4.0, {side:.1}]]"
        ),
    )
}

#[test]
fn a_10_km_house_is_refused_before_any_grid_is_allocated() {
    // `House::parse` refuses it: nothing (solids, grids) is built from a house that
    // does not parse. Its 5 cm grid would be 4·10¹⁰ cells; 1 km used to take 3.8 GB.
    for side in [10_000.0, 1_000.0] {
        let e = House::parse(Path::new("edited.toml"), &stretched(side), &classes())
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("edited.toml: "), "{e}");
        // The west wall's outer face is at x = -0.05.
        assert!(
            e.contains(&format!("spans {:.2} m along x", side + 0.05))
                && e.contains("from wall 0 `from` at x = -0.05")
                && e.contains(&format!(
                    "to room `living_0` outline point 1 at x = {side:.2}"
                ))
                && e.contains("limit of 40 m per side")
                && e.contains("MAX_HOUSE_EXTENT"),
            "{e}"
        );
    }
}

/// The fixture with the living room stretched to `x` metres east (4 m deep).
fn stretched_east(x: f64) -> String {
    fixture().replace(
        LIVING_OUTLINE,
        &format!("outline = [[4.0, 0.0], [{x:.1}, 0.0], [{x:.1}, 4.0], [4.0, 4.0]]"),
    )
}

#[test]
fn a_38_m_house_is_within_the_extent_limit() {
    // A later issue wants a 38 m long house; the limits must not stand in its way
    // (38 m × 4 m: its diagonal is 38.3 m).
    let house = House::parse(Path::new("edited.toml"), &stretched_east(38.0), &classes()).unwrap();
    house.check_limits(Path::new("edited.toml")).unwrap();
}

#[test]
fn a_house_whose_diagonal_exceeds_40_m_is_refused() {
    // 30 m × 30 m: within 40 m per side, but two corners are 42.5 m apart, beyond
    // the reach the mappers' maps are sized for.
    let e = House::parse(Path::new("edited.toml"), &stretched(30.0), &classes())
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("edited.toml: "), "{e}");
    assert!(
        e.contains("its diagonal is 42.5")
            && e.contains("limit of 40 m")
            && e.contains("MAX_HOUSE_DIAGONAL")
            && e.contains("room `living_0` outline point"),
        "{e}"
    );
}

#[test]
fn a_far_away_object_counts_towards_the_extent() {
    // The grids cover every solid, not only the rooms.
    let e = error_of(|t| {
        t.replace(
            "position = [6.5, 2.5, 0.0]",
            "position = [6.5, 5000.0, 0.0]",
        )
    });
    assert!(
        e.contains("along y") && e.contains("object `chair_0`") && e.contains("MAX_HOUSE_EXTENT"),
        "{e}"
    );
}

/// `n` cabinets appended to the fixture, all at the same spot of the living room.
fn with_cabinets(n: usize) -> String {
    let mut text = fixture();
    for k in 0..n {
        text.push_str(&format!(
            "\n[[object]]\nid = \"cabinet_{k}\"\nclass = \"cabinet\"\nsize = [0.5, 0.4, 0.8]\nposition = [5.0, 1.0, 0.0]\n"
        ));
    }
    text
}

#[test]
fn too_many_objects_are_refused_with_the_limit_named() {
    // 3 objects in the fixture: one over the limit.
    let e = House::parse(
        Path::new("edited.toml"),
        &with_cabinets(MAX_OBJECTS - 2),
        &classes(),
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.starts_with("edited.toml: ")
            && e.contains(&format!("{} `[[object]]` tables", MAX_OBJECTS + 1))
            && e.contains(&format!("limit of {MAX_OBJECTS}"))
            && e.contains("MAX_OBJECTS"),
        "{e}"
    );
}

#[test]
fn overlapping_objects_report_the_first_problems_and_count_the_rest() {
    // As many objects as the limit allows, all on one spot: about two million
    // overlapping pairs, which used to make a 151 MB message.
    let c = classes();
    let path = Path::new("edited.toml");
    let house = House::parse(path, &with_cabinets(MAX_OBJECTS - 3), &c).unwrap();
    let solids = Solids::build(&house, &c);
    let trav = Traversability::build(&house, &solids);
    let all = validate(&house, &c, &solids, &trav).unwrap_err().len();
    assert!(all > 1_000_000, "{all}");
    let e = validate_file(path, &house, &c, &solids, &trav)
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("edited.toml: objects `cabinet_0` and `cabinet_1` overlap"),
        "{}",
        &e[..200]
    );
    assert_eq!(e.matches(" overlap (by ").count(), MAX_LISTED_ISSUES, "{e}");
    assert!(
        e.ends_with(&format!(
            "… and {} more ({all} issues in all)",
            all - MAX_LISTED_ISSUES
        )),
        "{e}"
    );
    assert!(e.len() < 2_000, "{} bytes", e.len());
}

#[test]
fn a_self_intersecting_room_outline_is_refused() {
    // A small crossing near a corner (its area is nearly the room's, and it used to
    // load) and a figure-eight (its lobes cancel: it used to be "zero area").
    let e = error_of(|t| {
        t.replace(
            KITCHEN_OUTLINE,
            "outline = [[0.0, 0.0], [4.0, 0.0], [4.0, 4.0], [0.0, 4.0], [0.1, 4.1]]",
        )
    });
    assert!(
        e.starts_with("edited.toml: room `kitchen_0`'s outline crosses itself between edge 2 ([4.0, 4.0] → [0.0, 4.0]) and edge 4 ([0.1, 4.1] → [0.0, 0.0])"),
        "{e}"
    );
    let e = error_of(|t| {
        t.replace(
            LIVING_OUTLINE,
            "outline = [[4.0, 0.0], [8.0, 4.0], [8.0, 0.0], [4.0, 4.0]]",
        )
    });
    assert!(
        e.starts_with("edited.toml: room `living_0`'s outline crosses itself between edge 0 ")
            && e.contains("and edge 2 "),
        "{e}"
    );
}

#[test]
fn camera_out_of_range_says_the_valid_range() {
    let cam = CameraConfig {
        width: 1280,
        ..CameraConfig::default()
    };
    let e = cam.validate().unwrap_err().to_string();
    assert!(
        e.contains("width") && e.contains("16") && e.contains("640"),
        "{e}"
    );
}
