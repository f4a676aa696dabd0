//! The geodesic map queries of goal policies (`state.belief_regions`,
//! `state.distance_to`) and the `belief_search` goal policy on hand-made maps.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use navlab::script::{CloseView, Decision, DecisionState, GoalPolicy, MapSnapshot, Memory};

const RES: f32 = 0.1;

fn script(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../scripts/goal_policies")
        .join(name)
}

/// A `w × h` map at 0.1 m, origin (0, 0), one class ("mug"), from rows of text:
/// `#` obstacle, `.` free, a digit d a free cell of belief d / 10, `X` a detected
/// cell (1.0), `T` an obstacle cell (a table) of belief 0.5.
fn map(rows: &[&str]) -> MapSnapshot {
    let (w, h) = (rows[0].len(), rows.len());
    let mut sem = vec![0f32; w * h];
    let mut obs = vec![0f32; w * h];
    for (j, row) in rows.iter().enumerate() {
        assert_eq!(row.len(), w);
        for (i, ch) in row.bytes().enumerate() {
            let k = j * w + i;
            match ch {
                b'#' => obs[k] = 1.0,
                b'T' => {
                    obs[k] = 1.0;
                    sem[k] = 0.5;
                }
                b'X' => sem[k] = 1.0,
                b'0'..=b'9' => sem[k] = (ch - b'0') as f32 / 10.0,
                _ => {}
            }
        }
    }
    MapSnapshot::owned(w as u32, h as u32, RES, [0.0, 0.0], 1, sem).with_obstacle(obs)
}

/// The centre of cell (i, j), metres.
fn at(i: u32, j: u32) -> [f64; 2] {
    [(i as f64 + 0.5) * RES as f64, (j as f64 + 0.5) * RES as f64]
}

fn state(m: MapSnapshot, agent: [u32; 2], frontiers: Vec<([f32; 2], u32, f32)>) -> DecisionState {
    let p = at(agent[0], agent[1]);
    let close_view = Some(Arc::new(CloseView::new(m.width, m.height, RES, [0.0, 0.0])));
    DecisionState {
        goal: "mug".into(),
        goal_class: 0,
        step: 100,
        // Facing −y, where the tests put nothing to look at.
        pose: [p[0], p[1], -std::f64::consts::FRAC_PI_2],
        reason: "periodic".into(),
        current: "explore".into(),
        explored_fraction: 0.5,
        explored_m2: 10.0,
        frontiers,
        detections: vec![],
        class_names: Arc::new(vec!["mug".into()]),
        map: Arc::new(m),
        params: rhai::Map::new(),
        memory: Memory::default(),
        hfov_deg: 79.0,
        close_view,
    }
}

/// Runs `body` as the body of `decide(s)` and returns what it evaluates to
/// through a `go_to` / `look_at` decision: a query's numbers come back as the
/// coordinates of a look_at (a test-only channel).
fn query(st: DecisionState, expr: &str) -> (f32, f32) {
    let src = format!("fn decide(s) {{ let v = {expr}; look_at(v[0], v[1]) }}");
    match GoalPolicy::compile(Path::new("q.rhai"), &src)
        .unwrap()
        .decide(st)
        .unwrap()
    {
        Decision::LookAt { x, y } => (x, y),
        d => panic!("{d:?}"),
    }
}

/// A wall at column 10, rows 0–8, with the gap below it (rows 9–11).
const WALL: [&str; 12] = [
    "..........#.........",
    "..........#.........",
    "..........#....5....",
    "..........#.........",
    "..........#.........",
    "..........#.........",
    "..........#.........",
    "..........#.........",
    "..........#.........",
    "....................",
    "....................",
    "....................",
];

#[test]
fn distances_go_round_the_wall() {
    // From (5, 2) to the belief cell (15, 2): 1 m through the wall; round its end
    // the taut string touches the wall cell (10, 8)'s lower corners: 2·√(4.5² +
    // 6.5²) + 1 cells.
    // Fast marching adds about a cell at the corner (nav_common::reach).
    let around = (2.0 * (4.5f32.powi(2) + 6.5f32.powi(2)).sqrt() + 1.0) * RES;
    let (d, n) = query(
        state(map(&WALL), [5, 2], vec![]),
        "{ let r = s.belief_regions(\"mug\", 0.3, 0.0); [r[0].distance, r.len()] }",
    );
    assert_eq!(n, 1.0);
    assert!(d >= around - 0.01 && d < around + 0.15, "{d} vs {around}");
    // Within 0.3 m of it, with a line of sight: about 0.3 m shorter.
    let (d3, _) = query(
        state(map(&WALL), [5, 2], vec![]),
        "{ let r = s.belief_regions(\"mug\", 0.3, 0.3); [r[0].distance, 0] }",
    );
    assert!(d3 < d - 0.2 && d3 >= d - 0.3 - 0.05, "{d3} vs {d}");
    // distance_to gives the same for the region's cells.
    let (dt, _) = query(
        state(map(&WALL), [5, 2], vec![]),
        "[s.distance_to([[15, 2]], 0.0), 0]",
    );
    assert!((dt - d).abs() < 1e-6, "{dt} vs {d}");
    // Along a free row the distance is exact.
    let (dr, _) = query(
        state(map(&WALL), [15, 9], vec![]),
        "[s.distance_to([[5, 9]], 0.0), 0]",
    );
    assert!((dr - 1.0).abs() < 1e-4, "{dr}");
}

#[test]
fn an_enclosed_region_is_unreachable_and_comes_last() {
    let rows = [
        "..............",
        "..#####.......",
        "..#.7.#....5..",
        "..#...#.......",
        "..#####.......",
        "..............",
    ];
    // Radius 1 cell: every viewpoint is inside the box.
    let src = "fn decide(s) { let r = s.belief_regions(\"mug\", 0.3, 0.1);
        if r.len() == 2 && r[0].distance != () && r[1].distance == () && r[1].max > 0.6
            && s.distance_to([[4, 2]], 0.1) == () { stop() } else { look_around() } }";
    let d = GoalPolicy::compile(Path::new("u.rhai"), src)
        .unwrap()
        .decide(state(map(&rows), [0, 0], vec![]))
        .unwrap();
    assert_eq!(d, Decision::Stop);
}

fn policy() -> GoalPolicy {
    GoalPolicy::load(&script("belief_search.rhai")).unwrap()
}

/// A room 6 × 3 m: the agent at cell (2, 15); a small region of table cells 1.2 m
/// east of it (2 × 2 cells of 0.5: mass 2), a big one 3.8 m east (10 × 10 of 0.5:
/// mass 50). The nearest region is the small one; per metre the big one is worth
/// more.
fn two_tables() -> Vec<String> {
    let mut rows = vec![vec![b'.'; 60]; 30];
    for row in &mut rows[14..16] {
        row[14..16].fill(b'T');
    }
    for row in &mut rows[10..20] {
        row[40..50].fill(b'T');
    }
    rows.into_iter()
        .map(|r| String::from_utf8(r).unwrap())
        .collect()
}

fn rows(v: &[String]) -> Vec<&str> {
    v.iter().map(|s| s.as_str()).collect()
}

fn cells_in(d: &Decision) -> (Vec<[u32; 2]>, bool, Option<f32>) {
    match d {
        Decision::GoTo {
            cells,
            stop,
            radius,
        } => (cells.clone(), *stop, *radius),
        d => panic!("expected go_to, got {d:?}"),
    }
}

#[test]
fn the_region_with_more_mass_per_metre_wins_over_the_nearest() {
    let t = two_tables();
    let st = state(map(&rows(&t)), [2, 15], vec![]);
    let (cells, stop, radius) = cells_in(&policy().decide(st).unwrap());
    assert!(!stop);
    assert_eq!(radius, Some(1.0));
    assert_eq!(cells.len(), 100, "the big table");
    assert!(cells.contains(&[40, 10]));
    // The far table reduced to two cells of belief (mass 1, the rest of it plain
    // obstacle): now the near small table is worth more per metre.
    let mut m = t.clone();
    for (j, row) in m.iter_mut().enumerate() {
        let mut b = row.clone().into_bytes();
        for (i, c) in b.iter_mut().enumerate() {
            if (40..50).contains(&i) && (10..20).contains(&j) && !(j == 10 && (40..42).contains(&i))
            {
                *c = b'#';
            }
        }
        *row = String::from_utf8(b).unwrap();
    }
    let st = state(map(&rows(&m)), [2, 15], vec![]);
    let params = rhai::Map::from_iter([("min_size".into(), rhai::Dynamic::from_int(1))]);
    let st = DecisionState { params, ..st };
    let (cells, ..) = cells_in(&policy().decide(st).unwrap());
    assert_eq!(cells.len(), 4, "the small near table: {cells:?}");
}

#[test]
fn flat_beliefs_explore_the_nearest_frontier_and_a_frontier_can_beat_a_weak_region() {
    let flat = [".........."; 8];
    let fr = vec![([0.6, 0.2], 12, 3.5), ([0.2, 0.6], 40, 5.0)];
    let st = state(map(&flat), [2, 2], fr.clone());
    assert_eq!(
        policy().decide(st).unwrap(),
        Decision::Explore { frontier: 0 }
    );
    // A weak region (4 cells of 0.3: mass 1.2, 2 m away) is worth less than a
    // frontier 3.5 m away (10 / 5.5): explore; with frontier_value 1 it is searched.
    let mut rows = flat.map(|r| r.to_string());
    for row in &mut rows[2..4] {
        row.replace_range(6..8, "33");
    }
    let r = rows.iter().map(|s| s.as_str()).collect::<Vec<_>>();
    let st = state(map(&r), [2, 2], fr.clone());
    assert_eq!(
        policy().decide(st).unwrap(),
        Decision::Explore { frontier: 0 }
    );
    let params = rhai::Map::from_iter([("frontier_value".into(), rhai::Dynamic::from_float(1.0))]);
    let st = DecisionState {
        params,
        ..state(map(&r), [2, 2], fr)
    };
    let (cells, ..) = cells_in(&policy().decide(st).unwrap());
    assert_eq!(cells.len(), 4);
}

#[test]
fn with_frontier_belief_a_frontier_next_to_unreached_belief_wins_over_a_nearer_one() {
    // A 5 × 5 m room; inside a solid block of wall (1.9–4.5 m square) 4 × 4 free
    // cells of belief 0.5 (mass 8) at (3.0–3.4 m): no free cell within the view
    // radius (1 m) is reachable, so it is no goal of its own yet. Frontier 0 is
    // 3.5 m away, frontier 1 (at the block's west face) 5 m away.
    let mut grid = vec![vec![b'.'; 50]; 50];
    for (j, row) in grid.iter_mut().enumerate().take(45).skip(19) {
        for (i, c) in row.iter_mut().enumerate().take(45).skip(19) {
            let inside = (30..34).contains(&j) && (30..34).contains(&i);
            *c = if inside { b'5' } else { b'#' };
        }
    }
    let text: Vec<String> = grid
        .into_iter()
        .map(|r| String::from_utf8(r).unwrap())
        .collect();
    let fr = vec![([0.6, 0.2], 12, 3.5), ([1.85, 3.15], 12, 5.0)];
    let decide = |params: &[(&str, f64)]| {
        let params = params
            .iter()
            .map(|&(k, v)| (k.into(), rhai::Dynamic::from_float(v)))
            .collect();
        let st = DecisionState {
            params,
            ..state(map(&rows(&text)), [2, 2], fr.clone())
        };
        policy().decide(st).unwrap()
    };
    // Alike frontiers: the nearest (10 / 5.5 against 10 / 7).
    assert_eq!(
        decide(&[("frontier_belief", 0.0)]),
        Decision::Explore { frontier: 0 }
    );
    // 10 + 10 × 8 = 90 for frontier 1: 90 / 7 against 10 / 5.5.
    assert_eq!(
        decide(&[("frontier_belief", 10.0)]),
        Decision::Explore { frontier: 1 }
    );
    // The mass counts only within frontier_radius (2 m by default) of a frontier:
    // the region's centre (3.2, 3.2) is 1.35 m from frontier 1, so at 1 m it adds
    // nothing and the nearest frontier wins again.
    assert_eq!(
        decide(&[("frontier_belief", 10.0), ("frontier_radius", 1.0)]),
        Decision::Explore { frontier: 0 }
    );
}

/// One decide call with `reason`, sharing `memory`.
fn step(
    m: &[&str],
    agent: [u32; 2],
    yaw: f64,
    reason: &str,
    memory: &Memory,
    frontiers: Vec<([f32; 2], u32, f32)>,
) -> Decision {
    let mut st = state(map(m), agent, frontiers);
    st.pose[2] = yaw;
    st.reason = reason.into();
    st.memory = memory.clone();
    policy().decide(st).unwrap()
}

#[test]
fn a_searched_region_is_faced_and_never_targeted_again() {
    let t = two_tables();
    let r = rows(&t);
    let mem = Memory::default();
    let fr = vec![([0.2, 2.5], 10, 30.0)];
    // Far from everything: the big table.
    let (cells, ..) = cells_in(&step(&r, [2, 15], 0.0, "start", &mem, fr.clone()));
    assert_eq!(cells.len(), 100);
    // Arrived next to it (west side, facing away): face its centre.
    let d = step(
        &r,
        [35, 15],
        std::f64::consts::PI,
        "reached",
        &mem,
        fr.clone(),
    );
    let Decision::LookAt { x, y } = d else {
        panic!("{d:?}")
    };
    assert!(
        (x - 4.5).abs() < 0.06 && (y - 1.5).abs() < 0.06,
        "({x}, {y})"
    );
    // Faced it: searched. The next choice is the small table, and so it stays,
    // from anywhere, however much mass the big one has.
    let (cells, ..) = cells_in(&step(&r, [35, 15], 0.0, "faced", &mem, fr.clone()));
    assert_eq!(cells.len(), 4);
    let (cells, ..) = cells_in(&step(&r, [55, 15], 0.0, "periodic", &mem, fr.clone()));
    assert_eq!(cells.len(), 4);
    // Searched the small one too (found unreachable): the frontier, then with no
    // frontier left, giving up.
    assert_eq!(
        step(&r, [8, 15], 0.0, "unreachable", &mem, fr.clone()),
        Decision::Explore { frontier: 0 }
    );
    assert_eq!(
        step(&r, [8, 15], 0.0, "reached", &mem, vec![]),
        Decision::Stop
    );
}

/// A 9 × 5 camera with a 90° field of view at 0.9 m, as `CloseView` projects it.
fn close_projector() -> nav_common::projection::Projector {
    nav_common::projection::Projector::new(nav_common::projection::ProjectionConfig {
        width: 9,
        height: 5,
        hfov_deg: 90.0,
        camera_height: 0.9,
        min_depth: 0.1,
        max_depth: 10.0,
        obstacle_min_h: 0.25,
        obstacle_max_h: 1.5,
        obstacle_votes: 1,
        explored_votes: 1,
        ray_fill: false,
    })
}

#[test]
fn a_region_seen_from_close_between_decisions_is_not_driven_back_to() {
    // The big table's west side (column 40, x = 4.0–4.1 m) seen from 0.55 m: the
    // agent passed it at (3.5, 1.5) facing east, a flat surface 0.55 m ahead.
    let t = two_tables();
    let mut cv = CloseView::new(60, 30, RES, [0.0, 0.0]);
    cv.record(&close_projector(), &[0.55f32; 45], [3.5, 1.5, 0.0]);
    let seen = Arc::new(cv);
    let with = |params: &[(&str, f64)]| {
        let st = state(map(&rows(&t)), [2, 15], vec![]);
        let params = params
            .iter()
            .map(|&(k, v)| (k.into(), rhai::Dynamic::from_float(v)))
            .collect();
        let st = DecisionState {
            params,
            close_view: Some(seen.clone()),
            ..st
        };
        cells_in(&policy().decide(st).unwrap()).0.len()
    };
    // Nine of its west column's ten cells (the camera's nine pixel columns, each a
    // point per row) have been seen from within 1 m: 9 % of the table.
    let side: Vec<[u32; 2]> = (10..20).map(|j| [40, j]).collect();
    assert_eq!(seen.seen_within(&side, 1.0), 0.9);
    // Off (the default), or the view not close enough: the big table, as before.
    assert_eq!(with(&[]), 100);
    assert_eq!(with(&[("seen_range", 0.4), ("seen_share", 0.05)]), 100);
    // Seen close, and 5 % is enough to count as searched: the small table.
    assert_eq!(with(&[("seen_range", 1.0), ("seen_share", 0.05)]), 4);
    // Not enough seen to skip it, but its mass counts only for the unseen 91 %:
    // still worth more per metre than the small table (mass 45.5 against 2).
    assert_eq!(with(&[("seen_range", 1.0), ("seen_share", 0.5)]), 100);
}

#[test]
fn a_region_in_view_within_the_view_radius_counts_as_searched() {
    let t = two_tables();
    let r = rows(&t);
    let mem = Memory::default();
    // 0.85 m west of the small table's centre (1.5, 1.5), looking east at it.
    let fr = vec![([0.2, 2.5], 10, 30.0)];
    let (cells, ..) = cells_in(&step(&r, [6, 15], 0.0, "periodic", &mem, fr.clone()));
    assert_eq!(
        cells.len(),
        100,
        "the big table, and the small one was looked at"
    );
    // Facing away from it, it would not count: a fresh memory, the same place
    // facing west, the big table still wins, but the small one stays unsearched:
    // once the big one is searched, the small one is next.
    let mem2 = Memory::default();
    step(
        &r,
        [6, 15],
        std::f64::consts::PI,
        "periodic",
        &mem2,
        fr.clone(),
    );
    step(
        &r,
        [35, 15],
        std::f64::consts::PI,
        "reached",
        &mem2,
        fr.clone(),
    );
    let (cells, ..) = cells_in(&step(&r, [35, 15], 0.0, "faced", &mem2, fr.clone()));
    assert_eq!(cells.len(), 4);
    // Whereas after the in-view pass, searching the big table leaves the frontier.
    step(
        &r,
        [35, 15],
        std::f64::consts::PI,
        "reached",
        &mem,
        fr.clone(),
    );
    assert_eq!(
        step(&r, [35, 15], 0.0, "faced", &mem, fr),
        Decision::Explore { frontier: 0 }
    );
}

#[test]
fn with_no_frontier_left_the_weak_regions_are_searched_before_stopping() {
    // A region of 0.1 (below the threshold 0.3), no frontier left.
    let rows = ["..........", "......11..", "......11..", ".........."];
    let mem = Memory::default();
    // Facing away from it (it is within the view radius).
    let (cells, ..) = cells_in(&step(
        &rows,
        [1, 1],
        std::f64::consts::PI,
        "periodic",
        &mem,
        vec![],
    ));
    assert_eq!(cells.len(), 4);
    assert!(matches!(
        step(&rows, [5, 1], 0.0, "reached", &mem, vec![]),
        Decision::LookAt { .. }
    ));
    assert_eq!(
        step(&rows, [5, 1], 0.0, "faced", &mem, vec![]),
        Decision::Stop
    );
}

#[test]
fn confirmed_cells_are_the_only_stop_goal() {
    let t = two_tables();
    let mut r = t.clone();
    r[2].replace_range(55..56, "X");
    let st = state(map(&rows(&r)), [5, 15], vec![]);
    assert_eq!(
        policy().decide(st).unwrap(),
        Decision::GoTo {
            cells: vec![[55, 2]],
            stop: true,
            radius: None
        }
    );
}

/// With 0/1 channels (the semantic_mapper) the policy decides what
/// detected_or_frontier decides.
#[test]
fn on_a_detector_only_map_it_is_detected_or_frontier() {
    let fbe = GoalPolicy::load(&script("detected_or_frontier.rhai")).unwrap();
    let detected = ["..........", "..##......", "..#X......", ".........."];
    let empty = [".........."; 4];
    let fr = vec![
        ([0.6, 0.2], 12, 3.5),
        ([0.2, 0.6], 40, 5.0),
        ([0.5, 0.5], 3, 1.0),
    ];
    for (m, f, step) in [
        (&detected[..], fr.clone(), 100),
        (&empty[..], fr.clone(), 100),
        (&empty[..], vec![], 100),
        (&empty[..], vec![], 3),
    ] {
        let mut a = state(map(m), [0, 0], f.clone());
        a.step = step;
        let mut b = state(map(m), [0, 0], f);
        b.step = step;
        // Frontiers come nearest first from the exploration policy.
        a.frontiers.sort_by(|x, y| x.2.total_cmp(&y.2));
        b.frontiers.sort_by(|x, y| x.2.total_cmp(&y.2));
        assert_eq!(policy().decide(a).unwrap(), fbe.decide(b).unwrap());
    }
}

/// The retry rule (`retry_after`), the same in both policies: target cells the
/// planner has just found unreachable are set aside for the frontiers for
/// `retry_after` steps and then tried again; with no frontier left they are tried
/// at once; without the parameter (the default) they are tried again at once.
#[test]
fn unreachable_targets_are_set_aside_for_retry_after_steps() {
    let fbe = GoalPolicy::load(&script("detected_or_frontier.rhai")).unwrap();
    let detected = ["..........", "..##......", "..#X......", ".........."];
    let fr = vec![([0.6, 0.2], 12, 3.5)];
    let target = Decision::GoTo {
        cells: vec![[3, 2]],
        stop: true,
        radius: None,
    };
    let explore = Decision::Explore { frontier: 0 };
    for p in [&fbe, &policy()] {
        for retry in [None, Some(30)] {
            let mem = Memory::default();
            let call = |step: i64, reason: &str, frontiers: &[([f32; 2], u32, f32)]| {
                let mut st = state(map(&detected), [0, 0], frontiers.to_vec());
                st.step = step;
                st.reason = reason.into();
                st.memory = mem.clone();
                if let Some(r) = retry {
                    st.params =
                        rhai::Map::from_iter([("retry_after".into(), rhai::Dynamic::from_int(r))]);
                }
                p.decide(st).unwrap()
            };
            assert_eq!(call(100, "periodic", &fr), target);
            if retry.is_none() {
                assert_eq!(call(110, "unreachable", &fr), target);
                continue;
            }
            assert_eq!(call(110, "unreachable", &fr), explore);
            assert_eq!(call(125, "reached", &fr), explore);
            assert_eq!(call(126, "reached", &[]), target, "no frontier: at once");
            assert_eq!(call(139, "periodic", &fr), explore, "still set aside");
            assert_eq!(call(140, "periodic", &fr), target, "30 steps on");
            // Unreachable again: set aside from then; an explore goal found
            // unreachable does not move the window.
            assert_eq!(call(141, "unreachable", &fr), explore);
            assert_eq!(call(160, "unreachable", &fr), explore);
            assert_eq!(call(171, "periodic", &fr), target);
        }
    }
}

const EXPERIMENT: &str = r#"
let nslam = #{ mapper: "semantic_mapper", exploration: "frontier", planner: "fmm_planner" };
#{
    episodes: "train",
    seed: 5,
    baselines: [
        nslam + #{ name: "fbe", goal_policy: "detected_or_frontier" },
        nslam + #{ name: "belief", goal_policy: "belief_search" },
        nslam + #{ name: "prior", mapper: "commonsense_mapper", goal_policy: "belief_search" },
    ],
}
"#;

/// Runs `experiment` (text) beside copies of the shipped policies plus `extra`
/// (name, text) for `max_steps` steps, 1 episode per group.
fn run_real(
    experiment: &str,
    extra: &[(&str, &str)],
    max_steps: u32,
) -> Vec<navlab::eval::EpisodeRecord> {
    use navlab::runtime::run::{prepare, RunOptions};
    use navlab::sim::agent::AgentConfig;
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let opts = RunOptions {
        episodes_per_group: Some(1),
        agent: AgentConfig {
            max_steps,
            ..AgentConfig::default()
        },
        ..RunOptions::default()
    };
    // The experiment beside copies of the policies, as in scripts/.
    static RUNS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let n = RUNS.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
    let dir = std::env::temp_dir().join(format!("navlab_belief_search_{}_{n}", std::process::id()));
    std::fs::create_dir_all(dir.join("experiments")).unwrap();
    std::fs::create_dir_all(dir.join("goal_policies")).unwrap();
    for p in ["belief_search.rhai", "detected_or_frontier.rhai"] {
        std::fs::copy(script(p), dir.join("goal_policies").join(p)).unwrap();
    }
    for (name, text) in extra {
        std::fs::write(dir.join("goal_policies").join(name), text).unwrap();
    }
    let path = dir.join("experiments/x.rhai");
    std::fs::write(&path, experiment).unwrap();
    let prep = prepare(&root.join("scenes"), &path, opts).unwrap();
    let mut out = Vec::new();
    prep.run_all(&Default::default(), |r| {
        out.push(r.clone());
        Ok(())
    })
    .unwrap();
    std::fs::remove_dir_all(&dir).ok();
    out
}

/// look_at in a real episode: a point straight behind the agent takes six turns
/// of 30° (then it is within a quarter of the 79° view), and the policy hears
/// "faced" at the seventh step.
#[test]
fn look_at_turns_a_real_agent_until_the_point_is_in_view() {
    let policy = "fn decide(s) {
        if s.reason == \"faced\" { return stop(); }
        let d = 3.0;
        look_at(s.x - d * s.yaw.cos(), s.y - d * s.yaw.sin())
    }";
    let exp = r#"#{ episodes: "train", seed: 1, baselines: [#{ name: "turn",
        mapper: "semantic_mapper", exploration: "frontier", planner: "fmm_planner",
        goal_policy: "turn_around" }] }"#;
    let out = run_real(exp, &[("turn_around.rhai", policy)], 40);
    assert_eq!(out.len(), 2);
    for r in &out {
        assert!(r.error.is_none(), "{r:?}");
        assert_eq!(r.outcome, navlab::eval::Outcome::GaveUp, "{r:?}");
        assert_eq!(r.path_length, 0.0, "{r:?}");
        assert_eq!(r.steps, 7, "six turns, then the stop: {r:?}");
    }
}

/// Real episodes: with the semantic_mapper, belief_search drives exactly like
/// detected_or_frontier; with the commonsense_mapper it runs without error.
#[test]
fn real_episodes_agree_with_fbe_on_a_detector_only_map() {
    let out = run_real(EXPERIMENT, &[], 150);
    assert_eq!(out.len(), 3 * 2, "3 baselines × (1 big + 1 small)");
    assert!(out.iter().all(|r| r.error.is_none()), "{out:?}");
    let of = |b: &str| {
        let mut v: Vec<_> = out
            .iter()
            .filter(|r| r.baseline == b)
            .map(|r| {
                let mut r = r.clone();
                r.baseline.clear();
                r
            })
            .collect();
        v.sort_by_key(|r| r.key());
        v
    };
    assert_eq!(of("fbe"), of("belief"));
    assert!(of("prior").iter().any(|r| r.path_length > 1.0), "{out:?}");
    // The steps on regions that held no goal instance are some of the approach
    // steps, their goals some of the approach goals.
    use navlab::eval::GoalKind;
    for r in &out {
        let g = r
            .goal_steps
            .expect("every record says where its steps went");
        assert_eq!(g.steps.iter().sum::<u32>(), r.steps);
        assert!(
            g.empty_approach[0] <= g.steps_of(GoalKind::Approach),
            "{g:?}"
        );
        assert!(
            g.empty_approach[1] <= g.goals_of(GoalKind::Approach),
            "{g:?}"
        );
    }
}

/// A decide call that asks for the belief regions' distances on the default
/// 1632² map, with bounds spanning a 30 m house of 5 m rooms and 36 tables with
/// belief: the time is printed (`--nocapture`); the bound asserted is loose (the
/// machine may be busy), the target is well under 20 ms.
#[test]
fn belief_regions_on_a_house_sized_map_are_fast() {
    let n = 1632usize;
    let (b0, b1) = (516usize, 1116usize); // 600 cells = 30 m
    let mut sem = vec![0f32; n * n];
    let mut obs = vec![0f32; n * n];
    for j in b0..b1 {
        for i in b0..b1 {
            let (li, lj) = (i - b0, j - b0);
            // Walls every 100 cells (5 m), with a 1 m doorway in each room side.
            let wall = (li % 100 == 0 && !(40..60).contains(&(lj % 100)))
                || (lj % 100 == 0 && !(40..60).contains(&(li % 100)));
            // A 12 × 12-cell table in each room, with belief on it.
            let table = (20..32).contains(&(li % 100)) && (20..32).contains(&(lj % 100));
            if wall || table {
                obs[j * n + i] = 1.0;
            }
            if table {
                sem[j * n + i] = 0.4;
            }
        }
    }
    let snap = || {
        MapSnapshot::owned(n as u32, n as u32, 0.05, [-40.8, -40.8], 1, sem.clone())
            .with_obstacle(obs.clone())
            .with_bounds([b0 as u32, b0 as u32, b1 as u32, b1 as u32])
    };
    let mut st = state(snap(), [b0 as u32 + 250, b0 as u32 + 250], vec![]);
    // `state` places the agent for a 0.1 m map at the origin; this one is 0.05 m.
    st.pose = [
        -40.8 + (b0 as f64 + 250.5) * 0.05,
        -40.8 + (b0 as f64 + 250.5) * 0.05,
        0.0,
    ];
    let src = "fn decide(s) { let r = s.belief_regions(\"mug\", 0.3, 1.0, 4);
        let n = 0; for x in r { if x.distance != () { n += 1; } }
        look_at(r.len(), n) }";
    let p = GoalPolicy::compile(Path::new("t.rhai"), src).unwrap();
    let t = std::time::Instant::now();
    let d = p.decide(st).unwrap();
    let dt = t.elapsed();
    println!("belief_regions on 1632² with 30 m bounds: {dt:?}");
    // 36 tables, all reachable through the doorways.
    assert_eq!(d, Decision::LookAt { x: 36.0, y: 36.0 });
    assert!(dt.as_millis() < 200, "{dt:?}");
}

#[test]
fn only_policies_that_name_seen_within_get_a_close_view_and_others_are_told_why() {
    let scripts = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scripts/goal_policies");
    let none = rhai::Map::new();
    let mut close = rhai::Map::new();
    close.insert("seen_range".into(), rhai::Dynamic::from_float(1.5));
    // belief_search asks only with seen_range > 0 (its `uses_seen_within`).
    assert!(!policy().uses_close_view(&none).unwrap());
    assert!(policy().uses_close_view(&close).unwrap());
    let nearest = GoalPolicy::load(&scripts.join("detected_or_frontier.rhai")).unwrap();
    assert!(!nearest.uses_close_view(&close).unwrap());
    // A script that names it without saying when: always.
    let names = "fn decide(s) { if s.step > 1000 { s.seen_within([[1, 1]], 1.0); } look_around() }";
    let p = GoalPolicy::compile(Path::new("names.rhai"), names).unwrap();
    assert!(p.uses_close_view(&none).unwrap());
    // One whose answer is not a bool: an error naming the script and the function.
    let bad = "fn uses_seen_within(p) { 1 }\nfn decide(s) { s.seen_within([[1, 1]], 1.0); stop() }";
    let e = GoalPolicy::compile(Path::new("bad.rhai"), bad)
        .unwrap()
        .uses_close_view(&none)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("bad.rhai:1:") && e.contains("uses_seen_within returned a i64"),
        "{e}"
    );
    // A script that asks anyway, on a state without one (what the runtime would
    // give a script the scan missed): an error naming the function, not a zero.
    let path = Path::new("asks.rhai");
    let asks = "fn decide(state) {\n  let f = Fn(\"seen_\" + \"within\");\n  \
                let s = f.call(state, [[1, 1]], 1.0);\n  look_around()\n}\n";
    let p = GoalPolicy::compile(path, asks).unwrap();
    assert!(!p.uses_close_view(&none).unwrap());
    let st = DecisionState {
        close_view: None,
        ..state(map(&rows(&two_tables())), [2, 15], vec![])
    };
    let e = p.decide(st).unwrap_err().to_string();
    assert!(
        e.contains("asks.rhai:3:") && e.contains("no close view"),
        "{e}"
    );
}
