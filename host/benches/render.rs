//! Renderer throughput, single-threaded: frames per second at 160×120 and 640×480 on
//! the two_rooms fixture and on a larger furnished house built here (a 4 × 3 grid of
//! 4 m rooms joined by doorways, 10 objects per room), over a fixed list of poses.
//!
//! Criterion reports `thrpt` in elements/s; one element is one frame.
//!
//! Run without holding the cargo lock for long:
//! `cargo bench -p navlab --bench render --no-run`, then the printed executable with
//! `--bench`.

use std::f64::consts::TAU;
use std::hint::black_box;
use std::path::Path;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use navlab::scene::{ClassTable, Doorway, House, Object, Room, RoomKind, Solids, Split, Wall};
use navlab::sim::{CameraConfig, Pose, Renderer};

const ROOM: f64 = 4.0;
const COLS: usize = 4;
const ROWS: usize = 3;

/// Deterministic generator (a 64-bit LCG): the bench house must not change between runs.
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}

fn door(at: f64) -> Vec<Doorway> {
    vec![Doorway {
        at,
        width: 0.9,
        height: 2.0,
    }]
}

/// The 4 × 3 grid house; it goes through `House::parse`, so it passes the loader's
/// checks like any house file.
fn grid_house(classes: &ClassTable) -> House {
    let mut rooms = Vec::new();
    let mut walls = Vec::new();
    let mut objects = Vec::new();
    let (w, h) = (COLS as f64 * ROOM, ROWS as f64 * ROOM);
    for (from, to) in [
        ([0.0, 0.0], [w, 0.0]),
        ([w, 0.0], [w, h]),
        ([w, h], [0.0, h]),
        ([0.0, h], [0.0, 0.0]),
    ] {
        walls.push(Wall {
            from,
            to,
            doorways: vec![],
        });
    }
    let mut rng = Lcg(0x5EED_2024);
    let furniture = [
        "chair",
        "couch",
        "plant",
        "cabinet",
        "dining_table",
        "desk",
        "bookshelf",
        "side_table",
        "tv_stand",
        "wardrobe",
        "fridge",
        "nightstand",
    ];
    let small = ["mug", "book", "bowl"];
    for j in 0..ROWS {
        for i in 0..COLS {
            let (x0, y0) = (i as f64 * ROOM, j as f64 * ROOM);
            rooms.push(Room {
                id: format!("room_{i}_{j}"),
                kind: RoomKind::LivingRoom,
                outline: vec![
                    [x0, y0],
                    [x0 + ROOM, y0],
                    [x0 + ROOM, y0 + ROOM],
                    [x0, y0 + ROOM],
                ],
            });
            // Interior walls on the west and south sides, each with a doorway.
            if i > 0 {
                walls.push(Wall {
                    from: [x0, y0],
                    to: [x0, y0 + ROOM],
                    doorways: door(1.0 + (j % 2) as f64 * 2.0),
                });
            }
            if j > 0 {
                walls.push(Wall {
                    from: [x0, y0],
                    to: [x0 + ROOM, y0],
                    doorways: door(2.0),
                });
            }
            // Eight pieces of furniture and two small objects on receptacles.
            let mut receptacles = Vec::new();
            for k in 0..8 {
                let class = furniture[(rng.next() * furniture.len() as f64) as usize];
                let def = classes.get(classes.id(class).unwrap());
                let size = [0, 1, 2].map(|a| rng.range(def.size_min[a], def.size_max[a]));
                let id = format!("{class}_{i}_{j}_{k}");
                objects.push(Object {
                    id: id.clone(),
                    class: class.to_string(),
                    size,
                    position: [x0 + rng.range(0.7, 3.3), y0 + rng.range(0.7, 3.3), 0.0],
                    rotation: rng.range(0.0, 360.0),
                    on: None,
                });
                if def.receptacle {
                    receptacles.push(objects.len() - 1);
                }
            }
            for k in 0..2 {
                let Some(&r) = receptacles.get(k) else {
                    break;
                };
                let rec = objects[r].clone();
                let class = small[(rng.next() * small.len() as f64) as usize];
                let def = classes.get(classes.id(class).unwrap());
                objects.push(Object {
                    id: format!("{class}_{i}_{j}_{k}"),
                    class: class.to_string(),
                    size: def.size_min,
                    position: [rec.position[0], rec.position[1], rec.size[2]],
                    rotation: rec.rotation,
                    on: Some(rec.id),
                });
            }
        }
    }
    let house = House {
        name: "bench_grid".into(),
        split: Split::Other,
        seed: None,
        settings: None,
        wall_height: 2.5,
        wall_thickness: 0.1,
        rooms,
        walls,
        objects,
    };
    House::parse(Path::new("bench_grid.toml"), &house.to_toml(), classes).expect("valid house")
}

/// A fixed tour: five points per room, each at three headings.
fn grid_poses() -> Vec<Pose> {
    let mut rng = Lcg(7);
    let mut poses = Vec::new();
    for j in 0..ROWS {
        for i in 0..COLS {
            for _ in 0..5 {
                let x = i as f64 * ROOM + rng.range(0.4, 3.6);
                let y = j as f64 * ROOM + rng.range(0.4, 3.6);
                for _ in 0..3 {
                    poses.push(Pose::new(x, y, rng.range(0.0, TAU)));
                }
            }
        }
    }
    poses
}

fn fixture_poses() -> Vec<Pose> {
    let mut rng = Lcg(11);
    (0..60)
        .map(|_| {
            Pose::new(
                rng.range(0.4, 7.6),
                rng.range(0.4, 3.6),
                rng.range(0.0, TAU),
            )
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let classes = ClassTable::load(&root.join("scenes/classes.toml")).unwrap();
    let two_rooms = House::load(&root.join("tests/fixtures/two_rooms.toml"), &classes).unwrap();
    let grid = grid_house(&classes);
    let scenes = [
        (
            "two_rooms",
            Solids::build(&two_rooms, &classes),
            fixture_poses(),
        ),
        ("grid_4x3", Solids::build(&grid, &classes), grid_poses()),
    ];
    let mut group = c.benchmark_group("render");
    group.throughput(Throughput::Elements(1));
    for (w, h) in [(160, 120), (640, 480)] {
        let camera = CameraConfig {
            width: w,
            height: h,
            ..CameraConfig::default()
        };
        for (name, solids, poses) in &scenes {
            let renderer = Renderer::new(solids, &classes, camera).unwrap();
            let mut frame = renderer.new_frame();
            let id = BenchmarkId::new(
                format!("{w}x{h}"),
                format!("{name}/{}solids", solids.solids.len()),
            );
            group.bench_function(id, |b| {
                let mut k = 0;
                b.iter(|| {
                    renderer.render(&poses[k % poses.len()], &mut frame);
                    k += 1;
                    black_box(&frame.depth[0]);
                })
            });
        }
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
