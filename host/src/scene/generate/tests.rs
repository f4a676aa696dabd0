use std::path::{Path, PathBuf};

use super::*;
use crate::scene::house::RoomKind;
use crate::scene::stats::HouseStats;

/// Seeds of the checked-in houses, made with the v2 settings:
/// `generate_houses(TRAIN_SEED, 8, Split::Train, "train", ..)` and
/// `generate_houses(TEST_SEED, 2, Split::Test, "test", ..)`.
const TRAIN_SEED: u64 = 2026;
const TEST_SEED: u64 = 4242;

/// The first benchmark's houses (v1 settings, seeds 1 and 2), no longer checked in:
/// the SHA-256 of each file as it was, train_00…train_07 then test_00, test_01.
const V1_HOUSES: [(Split, &str, u64, &[&str]); 2] = [
    (
        Split::Train,
        "train",
        1,
        &[
            "98ef05cb476fc6d49a11dcd66bb613d1e5829a5365c63110422a8543ae062001",
            "f6411eb87c5fdbe5b061a0d07c7d3585587fc5ceefb1d62e660371e46bc2573b",
            "51499b9cb34256c09c027fa78d35eb8b6f3744f9cfc47aa1c577e67ddf9bd0c8",
            "651289ef106fec7eb772775362d34cf973fedad843bd5c4132f94bc2d79f3678",
            "27ca2768464436da5cdf4c638248ed5383a0ad87fa9e0ae99d8e6c2f23e756a8",
            "83006c7ca4b1c839303cb5a9aecdafee25f6032857371d779a674eedafa0b66f",
            "75ac71dc88f16d999f950d3f7588c3d135505290252166f1cda1ef48f9aa60ba",
            "fb6ad7f52119971e123d7229ca0a89d4282a92b682948000e0f608c0179b4836",
        ],
    ),
    (
        Split::Test,
        "test",
        2,
        &[
            "530e74b3e8bc4c9ff9534ae4f59cdc0c98ae37e992662ca31d5046639ae2aaa2",
            "43750965a4a9d2729442ce68ea366b57b50bd72fa8e67ba88930f3c35b396748",
        ],
    ),
];
const CHECKED_IN: [(Split, &str, u64, usize); 2] = [
    (Split::Train, "train", TRAIN_SEED, 8),
    (Split::Test, "test", TEST_SEED, 2),
];

struct Data {
    classes: ClassTable,
    affinity: AffinityTable,
    rooms: RoomsConfig,
}

fn scenes() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes")
}

/// The v1 settings, which made the checked-in houses.
const V1: &str = "generator/v1.toml";
/// The newest settings, with the difficulty settings.
const V2: &str = "generator/v2.toml";

fn data() -> Data {
    data_with(V1)
}

/// The settings of the checked-in houses.
fn checked_in_data() -> Data {
    data_with(V2)
}

/// `navlab scenes generate --settings scenes/generator/v1.toml --seed 1 --count 8
/// --split train` (and seed 2, 2 test houses) still writes the first benchmark's
/// houses byte for byte.
#[test]
fn the_v1_houses_stay_reproducible_from_their_seeds() {
    let d = data();
    for (split, prefix, seed, hashes) in V1_HOUSES {
        let houses = generate_houses(
            seed,
            hashes.len(),
            split,
            prefix,
            &d.classes,
            &d.affinity,
            &d.rooms,
        )
        .unwrap();
        for (h, want) in houses.iter().zip(hashes) {
            use sha2::Digest;
            let digest = sha2::Sha256::digest(house_file_text(h).as_bytes());
            let got: String = digest.iter().map(|b| format!("{b:02x}")).collect();
            assert_eq!(&got, want, "{} (v1, seed {seed})", h.name);
        }
    }
}

fn data_with(settings: &str) -> Data {
    let dir = scenes();
    let classes = ClassTable::load(&dir.join("classes.toml")).unwrap();
    let affinity = AffinityTable::load(&dir.join("affinity.toml"), &classes).unwrap();
    let rooms = RoomsConfig::load(&dir.join(settings), &classes).unwrap();
    Data {
        classes,
        affinity,
        rooms,
    }
}

fn generate(d: &Data, seed: u64) -> House {
    generate_house("g", Split::Other, seed, &d.classes, &d.affinity, &d.rooms)
        .unwrap_or_else(|e| panic!("{e}"))
}

/// What every generated house must satisfy beyond `validate`.
fn check_generated(h: &House, d: &Data) {
    let n = h.rooms.len();
    assert!((8..=12).contains(&n), "{}: {n} rooms", h.name);
    let count = |k: RoomKind| h.rooms.iter().filter(|r| r.kind == k).count();
    assert_eq!(count(RoomKind::Kitchen), 1);
    assert_eq!(count(RoomKind::DiningRoom), 1);
    assert_eq!(count(RoomKind::LivingRoom), 1);
    assert!((2..=3).contains(&count(RoomKind::Bedroom)));
    assert!(count(RoomKind::Bathroom) >= 1);
    assert!(count(RoomKind::Study) >= 1);
    assert!(count(RoomKind::Hallway) >= 1);
    let solids = Solids::build(h, &d.classes);
    let trav = Traversability::build(h, &solids);
    let stats = HouseStats::of(h, &d.classes, &trav);
    assert!(
        (100.0..=200.0).contains(&stats.total_area),
        "{}: {} m²",
        h.name,
        stats.total_area
    );
    for big in d.classes.in_group(Group::Big) {
        assert!(
            stats.count(d.classes.name(big)) >= 1,
            "{}: no {}",
            h.name,
            d.classes.name(big)
        );
    }
    let [lo, hi] = d.rooms.house.small_per_class;
    for small in d.classes.in_group(Group::Small) {
        let c = stats.count(d.classes.name(small));
        assert!(
            (lo..=hi).contains(&c),
            "{}: {c} {}",
            h.name,
            d.classes.name(small)
        );
    }
    // Small objects stand on receptacles their affinity row lists.
    for o in &h.objects {
        let c = d.classes.id(&o.class).unwrap();
        if d.classes.group(c) != Group::Small {
            continue;
        }
        let rec = &h.objects[h.object_index(o.on.as_deref().unwrap()).unwrap()];
        let rc = d.classes.id(&rec.class).unwrap();
        assert!(
            d.affinity.receptacles(c).iter().any(|&(r, _)| r == rc),
            "{} on {}",
            o.id,
            rec.id
        );
    }
    // Every room edge is covered by walls: the exterior is closed.
    for r in &h.rooms {
        for i in 0..4 {
            let (a, b) = (r.outline[i], r.outline[(i + 1) % 4]);
            let mid = [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0];
            for t in [0.05, 0.5, 0.95] {
                let p = [a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t];
                let covered = h.walls.iter().any(|w| {
                    (w.from[0] == w.to[0]
                        && w.from[0] == p[0]
                        && p[1] >= w.from[1].min(w.to[1])
                        && p[1] <= w.from[1].max(w.to[1]))
                        || (w.from[1] == w.to[1]
                            && w.from[1] == p[1]
                            && p[0] >= w.from[0].min(w.to[0])
                            && p[0] <= w.from[0].max(w.to[0]))
                });
                assert!(
                    covered,
                    "{}: edge of {} near {mid:?} has no wall",
                    h.name, r.id
                );
            }
        }
    }
    validate(h, &d.classes, &solids, &trav).unwrap_or_else(|issues| {
        panic!(
            "{}: {}",
            h.name,
            issues
                .iter()
                .map(|i| i.to_string())
                .collect::<Vec<_>>()
                .join("\n")
        )
    });
}

#[test]
fn rooms_config_loads() {
    let d = data();
    assert_eq!(d.rooms.rooms.len(), 7);
    assert_eq!(d.rooms.house.rooms, [8, 12]);
}

#[test]
fn generated_houses_meet_the_bounds() {
    let d = data();
    for seed in [3, 11, 12345] {
        let h = generate(&d, seed);
        check_generated(&h, &d);
    }
}

#[test]
fn generation_is_deterministic() {
    let d = data();
    let a = generate(&d, 77);
    let b = generate(&d, 77);
    assert_eq!(house_file_text(&a), house_file_text(&b));
    assert_eq!(a.seed, Some(77));
    let c = generate(&d, 78);
    assert_ne!(a.to_toml(), c.to_toml());
}

#[test]
fn batch_seeds_are_recorded_and_fit_toml() {
    let d = data();
    let hs = generate_houses(9, 2, Split::Test, "t", &d.classes, &d.affinity, &d.rooms).unwrap();
    assert_eq!(hs[0].name, "t_00");
    assert_eq!(hs[1].name, "t_01");
    assert_eq!(hs[1].seed, Some(house_seed(9, 1)));
    assert!(house_seed(u64::MAX, 3) <= i64::MAX as u64);
    let e = generate_house(
        "big",
        Split::Other,
        u64::MAX,
        &d.classes,
        &d.affinity,
        &d.rooms,
    )
    .unwrap_err();
    assert!(matches!(e, GenerateError::SeedTooLarge { .. }), "{e}");
}

#[test]
fn a_config_that_cannot_work_is_an_error() {
    let d = data();
    let mut rooms = d.rooms.clone();
    // No stoves or counters anywhere: fry pans have nowhere to go.
    for spec in rooms.rooms.values_mut() {
        spec.furniture
            .retain(|f| f.class != "stove" && f.class != "kitchen_counter");
    }
    let e = generate_house("x", Split::Other, 1, &d.classes, &d.affinity, &rooms).unwrap_err();
    assert!(e.to_string().contains("fry_pan"), "{e}");
}

fn config_error(text: &str) -> String {
    let d = data();
    RoomsConfig::parse(Path::new("v1.toml"), text, &d.classes)
        .unwrap_err()
        .to_string()
}

#[test]
fn config_errors_name_the_field() {
    let good = std::fs::read_to_string(scenes().join(V1)).unwrap();
    let e = config_error(&good.replace(r#"class = "couch""#, r#"class = "sofa""#));
    assert!(
        e.contains("room.living_room.furniture")
            && e.contains("`sofa`")
            && e.contains("known classes"),
        "{e}"
    );
    let e = config_error(&good.replace("[room.study]", "[room.office]"));
    assert!(
        e.contains("`[room.office]`") && e.contains("known types"),
        "{e}"
    );
    let e = config_error(&good.replace(r#"place = "front", of = "couch""#, r#"place = "front""#));
    assert!(e.contains("coffee_table") && e.contains("needs `of"), "{e}");
    let e = config_error(&good.replace(r#"of = "tv_stand""#, r#"of = "bookshelf""#));
    assert!(e.contains("listed earlier"), "{e}");
    let e = config_error(&good.replace("stack_prob = 0.5", "stack_prob = 1.5"));
    assert!(e.contains("house.stack_prob"), "{e}");
    let e = config_error(&good.replace("door_clearance = 0.6", "door_clearence = 0.6"));
    assert!(
        e.starts_with("v1.toml:") && e.contains("door_clearence"),
        "{e}"
    );
    let e = config_error(&good.replace(
        r#"{ class = "toilet", place = "wall" },"#,
        r#"{ class = "mug", place = "wall" },"#,
    ));
    assert!(e.contains("small goal classes"), "{e}");
}

/// The difficulty settings' ranges, names and cross-references are checked at load,
/// each message naming the field.
#[test]
fn difficulty_settings_errors_name_the_field() {
    let good = std::fs::read_to_string(scenes().join(V2)).unwrap();
    let e = config_error(&good.replace("empty_receptacles = 0.3", "empty_receptacles = 1.0"));
    assert!(
        e.contains("house.empty_receptacles") && e.contains("[0, 1)"),
        "{e}"
    );
    let e = config_error(&good.replace("empty_receptacles = 0.3", "empty_receptacles = -0.1"));
    assert!(e.contains("house.empty_receptacles"), "{e}");
    let e = config_error(&good.replace("empty_receptacles = 0.3", "empty_receptacle = 0.3"));
    assert!(e.contains("empty_receptacle"), "{e}");
    let e = config_error(&good.replace("clutter = [0, 2]", "clutter = [3, 1]"));
    assert!(
        e.contains("house.clutter") && e.contains("min <= max"),
        "{e}"
    );
    let e = config_error(&good.replace("small_per_class = [1, 1]", "small_per_class = [2, 1]"));
    assert!(e.contains("house.small_per_class"), "{e}");
    // Clutter classes: context classes that hold nothing.
    for (class, what) in [
        ("desk", "not a receptacle"),
        ("chair", "not a receptacle"),
        ("armchair", "unknown class"),
    ] {
        let bad = good.replacen(
            r#"clutter = ["wardrobe"]"#,
            &format!(r#"clutter = ["{class}"]"#),
            1,
        );
        let e = config_error(&bad);
        assert!(
            e.contains("room.dining_room.clutter") && e.contains(class) && e.contains(what),
            "{e}"
        );
    }
    let no_lists: String = good
        .lines()
        .filter(|l| !l.starts_with("clutter = [\""))
        .collect::<Vec<_>>()
        .join("\n");
    let e = config_error(&no_lists);
    assert!(
        e.contains("house.clutter") && e.contains("no room type"),
        "{e}"
    );
    let e = config_error(&good.replace(r#"name = "v2""#, r#"name = "v 2""#));
    assert!(e.contains("`name`"), "{e}");
    // `name` must be the file's stem: a copy keeps saying which file made a house.
    let dir = std::env::temp_dir().join(format!("navlab-gen-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let copy = dir.join("v2b.toml");
    std::fs::write(&copy, &good).unwrap();
    let d = data();
    let e = RoomsConfig::load(&copy, &d.classes)
        .unwrap_err()
        .to_string();
    assert!(e.contains(r#"name = "v2""#) && e.contains("`v2b`"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}

/// Settings no house can meet are refused before any attempt, naming the field.
#[test]
fn small_objects_that_cannot_fit_are_an_error_naming_the_setting() {
    let d = data_with(V2);
    let mut rooms = d.rooms.clone();
    rooms.house.small_per_class = [5000, 5000];
    let e = generate_house("x", Split::Other, 1, &d.classes, &d.affinity, &rooms).unwrap_err();
    let msg = e.to_string();
    assert!(
        matches!(e, GenerateError::Config(_)) && msg.contains("house.small_per_class"),
        "{msg}"
    );
}

/// When one house's receptacles cannot take its small objects, the attempt's error
/// names the settings and the numbers (and is the last error of an exhausted seed).
#[test]
fn a_house_short_of_receptacles_names_the_settings() {
    let d = data();
    let mut house = generate(&d, 5);
    house
        .objects
        .retain(|o| d.classes.group(d.classes.id(&o.class).unwrap()) != Group::Small);
    let mut rooms = d.rooms.clone();
    rooms.house.small_per_class = [60, 60];
    rooms.house.empty_receptacles = 0.9;
    let gen = Gen {
        classes: &d.classes,
        affinity: &d.affinity,
        cfg: &rooms,
        t: rooms.house.wall_thickness,
    };
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let e = gen
        .place_small(&mut rng, &mut house, &mut HashMap::new())
        .unwrap_err();
    assert!(e.contains("`house.empty_receptacles` = 0.9 left"), "{e}");
    assert!(
        e.starts_with("no receptacle for") || e.contains("house.small_per_class` = [60, 60]"),
        "{e}"
    );
}

/// v2 houses: valid, within their settings, recording the settings' name, with at
/// least the empty receptacles the setting asks for, and reproducible from the seed.
#[test]
fn v2_houses_meet_their_settings() {
    let d = data_with(V2);
    assert_eq!(d.rooms.name.as_deref(), Some("v2"));
    let h = generate(&d, 101);
    check_generated(&h, &d);
    assert_eq!(h.settings.as_deref(), Some("v2"));
    let text = house_file_text(&h);
    assert!(text.contains("scenes/generator/v2.toml") && text.contains("settings = \"v2\""));
    assert_eq!(text, house_file_text(&generate(&d, 101)));
    let hosts: BTreeSet<&str> = d
        .classes
        .in_group(Group::Small)
        .flat_map(|s| {
            d.affinity
                .receptacles(s)
                .iter()
                .map(|&(r, _)| d.classes.name(r))
        })
        .collect();
    let receptacles: Vec<&str> = h
        .objects
        .iter()
        .filter(|o| hosts.contains(o.class.as_str()))
        .map(|o| o.id.as_str())
        .collect();
    let bare = receptacles
        .iter()
        .filter(|&&id| !h.objects.iter().any(|o| o.on.as_deref() == Some(id)))
        .count();
    let want = (d.rooms.house.empty_receptacles * receptacles.len() as f64).floor() as usize;
    assert!(
        bare >= want,
        "{bare} of {} receptacles bare, want >= {want}",
        receptacles.len()
    );
}

/// Every checked-in house loads, passes `validate` and the generator's own bounds,
/// and is exactly what its recorded seed regenerates.
#[test]
fn checked_in_houses_are_valid_and_reproducible() {
    let d = checked_in_data();
    for (split, dir, seed, count) in CHECKED_IN {
        let mut names: Vec<String> = std::fs::read_dir(scenes().join(dir))
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.ends_with(".toml"))
            .collect();
        names.sort();
        let expected: Vec<String> = (0..count).map(|i| format!("{dir}_{i:02}.toml")).collect();
        assert_eq!(names, expected, "scenes/{dir}");
        for (i, file) in expected.iter().enumerate() {
            let path = scenes().join(dir).join(file);
            let text = std::fs::read_to_string(&path).unwrap();
            let house = House::load(&path, &d.classes).unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(house.split, split);
            assert_eq!(house.seed, Some(house_seed(seed, i)), "{file}");
            check_generated(&house, &d);
            let again = generate_house(
                &house.name,
                split,
                house.seed.unwrap(),
                &d.classes,
                &d.affinity,
                &d.rooms,
            )
            .unwrap();
            assert!(
                house_file_text(&again) == text,
                "{file} differs from what its seed generates; rerun `regenerate_checked_in_houses`"
            );
        }
    }
}

/// Rewrites `scenes/train` and `scenes/test` from the fixed seeds:
/// `cargo test -p navlab --lib regenerate_checked_in_houses -- --ignored`.
#[test]
#[ignore = "writes scenes/train and scenes/test"]
fn regenerate_checked_in_houses() {
    let d = checked_in_data();
    let mut all = Vec::new();
    for (split, dir, seed, count) in CHECKED_IN {
        let out = scenes().join(dir);
        std::fs::create_dir_all(&out).unwrap();
        let houses =
            generate_houses(seed, count, split, dir, &d.classes, &d.affinity, &d.rooms).unwrap();
        for h in houses {
            std::fs::write(out.join(format!("{}.toml", h.name)), house_file_text(&h)).unwrap();
            let solids = Solids::build(&h, &d.classes);
            let trav = Traversability::build(&h, &solids);
            all.push(HouseStats::of(&h, &d.classes, &trav));
        }
    }
    println!("{}", HouseStats::markdown_table(&all, &d.classes));
}
