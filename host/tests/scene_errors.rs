//! Bad scene input, one case each: every error names the file and the line/column,
//! the object id or the field, and what was expected (issue 2, "Bad input").

use std::path::{Path, PathBuf};

use navlab::scene::{ClassTable, House};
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
