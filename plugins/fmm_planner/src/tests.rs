//! The planner's tests: actions, walls, gaps, repaired and stopped fields, approach goals, parameters.

use super::*;
use navlab_plugin_api::abi_stable::std_types::{RSlice, RVec};
use navlab_plugin_api::{CameraInfo, Pose2};

fn info() -> EpisodeInfo {
    EpisodeInfo {
        classes: RVec::new(),
        class_groups: RVec::new(),
        goal_class: 0,
        camera: CameraInfo {
            width: 160,
            height: 120,
            hfov_deg: 79.0,
            height_m: 0.88,
            min_depth: 0.5,
            max_depth: 5.0,
        },
        forward_step: 0.25,
        turn_deg: 30.0,
        agent_radius: 0.18,
        max_steps: 500,
        seed: 0,
    }
}

/// A 100×100 map at 5 cm, all explored; `wall` cells are obstacles.
fn map(wall: &dyn Fn(usize, usize) -> bool) -> (Vec<f32>, Vec<f32>) {
    let n = 100;
    let obstacle = (0..n * n)
        .map(|k| if wall(k % n, k / n) { 1.0 } else { 0.0 })
        .collect();
    (obstacle, vec![1.0; n * n])
}

fn view<'a>(o: &'a [f32], e: &'a [f32]) -> MapView<'a> {
    MapView {
        width: 100,
        height: 100,
        channels: 0,
        resolution: 0.05,
        origin: [0.0, 0.0],
        obstacle: RSlice::from_slice(o),
        explored: RSlice::from_slice(e),
        semantic: RSlice::from_slice(&[]),
        bounds: [0, 0, 100, 100],
    }
}

fn agent(x: f32, y: f32, yaw: f32) -> AgentState {
    AgentState {
        pose: Pose2 { x, y, yaw },
        step: 0,
        collided: false,
        last_action: Action::TurnLeft,
    }
}

fn planner() -> FmmPlanner {
    let mut p = FmmPlanner::new(PlannerParams::default()).unwrap();
    p.reset(&info()).unwrap();
    p
}

#[test]
fn drives_toward_a_goal_ahead_and_turns_toward_one_behind() {
    let (o, e) = map(&|_, _| false);
    let mut p = planner();
    let goal = Goal {
        cells: vec![[80, 50]].into(),
        stop_on_arrival: true,
        approach_radius: 1.0,
    };
    let plan = p.plan(&view(&o, &e), &agent(1.0, 2.5, 0.0), &goal).unwrap();
    assert_eq!(
        (plan.action, plan.status),
        (Action::MoveForward, PlanStatus::Planning)
    );
    // Facing +y with the goal along +x: the goal is to the right.
    let plan = p
        .plan(
            &view(&o, &e),
            &agent(1.0, 2.5, std::f32::consts::FRAC_PI_2),
            &goal,
        )
        .unwrap();
    assert_eq!(plan.action, Action::TurnRight);
    // Within stop_distance of the goal: STOP, reached.
    let plan = p
        .plan(&view(&o, &e), &agent(3.75, 2.5, 0.0), &goal)
        .unwrap();
    assert_eq!(
        (plan.action, plan.status),
        (Action::Stop, PlanStatus::Reached)
    );
}

#[test]
fn goes_around_a_wall_not_into_it_and_reports_unreachable_goals() {
    // A wall at x = 2.5 m from y = 0 to 4 m, open above y = 4 m.
    let (o, e) = map(&|i, j| i == 50 && j < 80);
    let mut p = planner();
    let goal = Goal {
        cells: vec![[80, 20]].into(),
        stop_on_arrival: false,
        approach_radius: 0.0,
    };
    // 0.3 m in front of the wall, facing it: forward would touch it.
    let plan = p.plan(&view(&o, &e), &agent(2.2, 1.0, 0.0), &goal).unwrap();
    assert_ne!(plan.action, Action::MoveForward);
    assert_eq!(plan.status, PlanStatus::Planning);
    // A goal enclosed by obstacles is unreachable.
    let (o, e) = map(&|i, j| {
        (i == 70 || i == 90) && (10..=30).contains(&j)
            || (j == 10 || j == 30) && (70..=90).contains(&i)
    });
    let plan = p.plan(&view(&o, &e), &agent(1.0, 1.0, 0.0), &goal).unwrap();
    assert_eq!(plan.status, PlanStatus::Unreachable);
}

/// Follows the planner from `start` for at most `steps` steps, moving the agent
/// as the simulator would (the planner only moves where its body is clear).
/// Every (action, status) and the pose at the end.
fn drive(
    p: &mut FmmPlanner,
    v: &MapView<'_>,
    start: AgentState,
    goal: &Goal,
    steps: usize,
) -> (Vec<(Action, PlanStatus)>, Pose2) {
    let mut a = start;
    let mut out = Vec::new();
    for _ in 0..steps {
        let plan = p.plan(v, &a, goal).unwrap();
        out.push((plan.action, plan.status));
        if plan.status != PlanStatus::Planning || plan.action == Action::Stop {
            break;
        }
        step_agent(&mut a, plan.action);
    }
    (out, a.pose)
}

/// Moves the agent as the simulator would for an action other than STOP:
/// 0.25 m forward or a 30° turn.
fn step_agent(a: &mut AgentState, action: Action) {
    let t = 30f32.to_radians();
    match action {
        Action::MoveForward => {
            a.pose.x += a.pose.yaw.cos() * 0.25;
            a.pose.y += a.pose.yaw.sin() * 0.25;
        }
        Action::TurnLeft => a.pose.yaw += t,
        Action::TurnRight => a.pose.yaw -= t,
        Action::Stop => {}
    }
    a.last_action = action;
}

/// A gap of 7 cells (0.35 m) in a wall: the dilation (3 cells each side) leaves
/// its middle cell open, so the field runs through it, but the 0.36 m body does
/// not fit. The planner marks the gap when no step down the field is clear and
/// goes round the wall's end, instead of turning on the spot until it reports
/// the goal unreachable.
#[test]
fn a_gap_the_body_does_not_fit_is_marked_and_gone_round() {
    let (o, e) = map(&|i, j| i == 50 && j < 80 && !(48..=54).contains(&j));
    let mut p = planner();
    let goal = Goal {
        cells: vec![[80, 51]].into(),
        stop_on_arrival: false,
        approach_radius: 0.0,
    };
    let start = agent(1.0, 2.575, 0.0);
    let (trace, end) = drive(&mut p, &view(&o, &e), start, &goal, 400);
    assert_eq!(trace.last().map(|t| t.1), Some(PlanStatus::Reached));
    assert!(!trace.iter().any(|&(_, s)| s == PlanStatus::Unreachable));
    assert!(end.x > 3.5, "ended at {end:?}");
    // The gap (cells 48..=54 of column 50) was marked, where the agent stood
    // in front of it: it went round the wall's end, not through.
    let in_gap = |k: usize| (47..=55).contains(&(k / 100)) && (48..=51).contains(&(k % 100));
    assert!(
        (0..10_000).any(|k| p.collisions[k] && in_gap(k)),
        "nothing marked at the gap"
    );
}

/// [`step_agent`] in the 100 × 100 `world` (0.05 m cells): a step that would end
/// off the map or in an obstacle is a bump — no move, `collided` set.
fn step_in(world: &dyn Fn(usize, usize) -> bool, a: &mut AgentState, action: Action) {
    let before = a.pose;
    step_agent(a, action);
    let (i, j) = ((a.pose.x / 0.05) as usize, (a.pose.y / 0.05) as usize);
    if a.pose.x < 0.0 || a.pose.y < 0.0 || i >= 100 || j >= 100 || world(i, j) {
        a.pose = before;
        a.collided = true;
    } else {
        a.collided = false;
    }
}

/// Maps every wall cell of `world` within 1.5 m of the agent as an obstacle
/// of the 100 × 100 map `o` (0.05 m cells): what comes into view as it drives.
fn map_around(o: &mut [f32], world: &dyn Fn(usize, usize) -> bool, a: &AgentState) {
    let (ci, cj) = (a.pose.x / 0.05, a.pose.y / 0.05);
    for (k, v) in o.iter_mut().enumerate() {
        let (i, j) = (k % 100, k / 100);
        let d2 = (i as f32 + 0.5 - ci).powi(2) + (j as f32 + 0.5 - cj).powi(2);
        if world(i, j) && d2 <= 30.0 * 30.0 {
            *v = 1.0;
        }
    }
}

/// The drive tests' house on the 100 × 100 map: a wall along i = 40, one along
/// j = 70, and a 7 × 7 table at (75..82, 55..62).
fn walls_and_table(i: usize, j: usize) -> bool {
    (i == 40 && (10..70).contains(&j))
        || (j == 70 && (20..60).contains(&i))
        || ((75..82).contains(&i) && (55..62).contains(&j))
}

/// A stop goal on the table of [`walls_and_table`], approached within 1 m.
fn table_goal() -> Goal {
    Goal {
        cells: vec![[78, 58]].into(),
        stop_on_arrival: true,
        approach_radius: 1.0,
    }
}

/// A far cell driven to without stopping (an exploration goal).
fn far_goal() -> Goal {
    Goal {
        cells: vec![[90, 90]].into(),
        stop_on_arrival: false,
        approach_radius: 0.0,
    }
}

/// Obstacles come into view as the agent drives (every wall cell within 1.5 m
/// of it is mapped), toward a stop goal on a table and then toward a far cell:
/// the planner that repairs its field plans the same actions as one that solves
/// afresh, and holds the same field, bit for bit, at every step.
#[test]
fn a_repaired_field_plans_what_a_fresh_solve_plans() {
    let world = walls_and_table;
    let goals = [table_goal(), far_goal()];
    let mut fresh = FmmPlanner::new(PlannerParams {
        reuse_field: false,
        ..PlannerParams::default()
    })
    .unwrap();
    fresh.reset(&info()).unwrap();
    let mut repaired = planner();
    let mut a = agent(1.0, 2.0, 0.0);
    let mut o = vec![0f32; 100 * 100];
    let e = vec![1f32; 100 * 100];
    let (mut plans, mut reused, mut kept, mut marched) = (0, 0, 0, 0);
    for goal in &goals {
        for _ in 0..120 {
            map_around(&mut o, &world, &a);
            let want = fresh.plan(&view(&o, &e), &a, goal).unwrap();
            let got = repaired.plan(&view(&o, &e), &a, goal).unwrap();
            if let Some(r) = repaired.last_repair {
                reused += usize::from(!r.fresh);
                kept += r.kept;
                marched += r.marched;
            }
            assert_eq!((got.action, got.status), (want.action, want.status));
            let bits = |f: &Fmm| f.values().map(f32::to_bits).collect::<Vec<_>>();
            assert_eq!(bits(&repaired.fmm), bits(&fresh.fmm));
            plans += 1;
            if want.status != PlanStatus::Planning || want.action == Action::Stop {
                break;
            }
            step_agent(&mut a, want.action);
        }
    }
    assert!(plans > 30, "{plans} plans");
    // The repairs did keep most of the field on most steps.
    assert!(
        reused > plans / 2 && kept > marched,
        "{reused} of {plans} repaired, {kept} cells kept, {marched} marched"
    );
}

/// The field stopped at the agent's value (`stop_margin` 0) plans what the
/// field marched over the whole window plans, at every step of drives where
/// walls and clutter come into view (approach, stop and explore goals, from
/// several starts); and it marches fewer cells.
#[test]
fn a_field_stopped_at_the_agent_plans_what_the_whole_field_plans() {
    let mut rng = 0x9e37_79b9_7f4a_7c15u64;
    let mut clutter = vec![false; 100 * 100];
    for c in clutter.iter_mut() {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        *c = rng.is_multiple_of(300);
    }
    // None on or next to the starts.
    for (si, sj) in [(20usize, 40usize), (90, 12), (12, 92)] {
        for j in sj - 6..sj + 6 {
            for i in si - 6..(si + 6).min(100) {
                clutter[j * 100 + i] = false;
            }
        }
    }
    let world = |i: usize, j: usize| walls_and_table(i, j) || clutter[j * 100 + i];
    let goals = [
        table_goal(),
        far_goal(),
        Goal {
            cells: vec![[10, 85], [11, 85]].into(),
            stop_on_arrival: true,
            approach_radius: 0.0,
        },
    ];
    let (mut plans, mut moves, mut marched_stopped, mut marched_whole) = (0, 0, 0, 0);
    for start in [(1.0, 2.0, 0.0), (4.5, 0.6, 1.2), (0.6, 4.6, -0.5)] {
        let mut stopped = planner();
        let mut whole = planner();
        whole.stop_margin = f32::INFINITY;
        let mut a = agent(start.0, start.1, start.2);
        let mut o = vec![0f32; 100 * 100];
        let e = vec![1f32; 100 * 100];
        for goal in &goals {
            for _ in 0..150 {
                map_around(&mut o, &world, &a);
                let want = whole.plan(&view(&o, &e), &a, goal).unwrap();
                let got = stopped.plan(&view(&o, &e), &a, goal).unwrap();
                assert_eq!(
                    (got.action, got.status),
                    (want.action, want.status),
                    "plan {plans}"
                );
                marched_stopped += stopped.last_repair.map_or(0, |r| r.marched);
                marched_whole += whole.last_repair.map_or(0, |r| r.marched);
                plans += 1;
                if want.status != PlanStatus::Planning || want.action == Action::Stop {
                    break;
                }
                moves += usize::from(want.action == Action::MoveForward);
                step_in(&world, &mut a, want.action);
            }
        }
    }
    assert!(plans > 100 && moves > 50, "{plans} plans, {moves} moves");
    assert!(
        marched_stopped < marched_whole,
        "stopped {marched_stopped} vs whole {marched_whole} cells"
    );
}

fn centre(c: [u32; 2]) -> [f32; 2] {
    [(c[0] as f32 + 0.5) * 0.05, (c[1] as f32 + 0.5) * 0.05]
}

#[test]
fn a_goal_on_a_table_is_approached_whether_or_not_it_stops() {
    // A 0.5 m table at x 3.0–3.5 m, y 2.25–2.75 m; the goal cells on it.
    let table = |i: usize, j: usize| (60..70).contains(&i) && (45..55).contains(&j);
    let (o, e) = map(&table);
    let v = view(&o, &e);
    let cells: Vec<[u32; 2]> = vec![[64, 49], [65, 50]];
    let mut runs = Vec::new();
    for stop in [true, false] {
        let goal = Goal {
            cells: cells.clone().into(),
            stop_on_arrival: stop,
            approach_radius: 1.0,
        };
        let mut p = planner();
        let (trace, end) = drive(&mut p, &v, agent(0.5, 2.5, 0.0), &goal, 100);
        // Planning until next to the table, then reached (and STOP).
        let (last, before) = trace.split_last().unwrap();
        assert_eq!(*last, (Action::Stop, PlanStatus::Reached), "stop {stop}");
        assert!(before.len() >= 4, "{trace:?}");
        assert!(before.iter().all(|&(_, s)| s == PlanStatus::Planning));
        let g = centre([65, 50]);
        let d = ((end.x - g[0]).powi(2) + (end.y - g[1]).powi(2)).sqrt();
        assert!(d <= 1.0 + 0.8, "ended {d} m from the goal at {end:?}");
        assert!(end.x < 3.0, "on the near side of the table: {end:?}");
        runs.push(trace);
    }
    // The same drive for a stop and a non-stop goal.
    assert_eq!(runs[0], runs[1]);
    // An explore goal (approach_radius 0) is the cells themselves, as before:
    // on the table, out of reach.
    let goal = Goal {
        cells: cells.into(),
        stop_on_arrival: false,
        approach_radius: 0.0,
    };
    let plan = planner().plan(&v, &agent(0.5, 2.5, 0.0), &goal).unwrap();
    assert_eq!(plan.status, PlanStatus::Unreachable);
}

#[test]
fn a_goal_seen_only_from_an_enclosed_pocket_is_approached_as_close_as_the_map_allows() {
    // The table of the test above inside a closed ring of chairs 2 cells away:
    // only the gap between them sees the goal, and the gap cannot be entered.
    let table = |i: usize, j: usize| (60..70).contains(&i) && (45..55).contains(&j);
    let ring = |i: usize, j: usize| {
        (57..73).contains(&i) && (42..58).contains(&j) && (i == 57 || i == 72 || j == 42 || j == 57)
    };
    let (o, e) = map(&|i, j| table(i, j) || ring(i, j));
    let v = view(&o, &e);
    let goal = Goal {
        cells: vec![[65, 50]].into(),
        stop_on_arrival: true,
        approach_radius: 1.0,
    };
    let mut p = planner();
    let (trace, end) = drive(&mut p, &v, agent(0.5, 2.5, 0.0), &goal, 100);
    assert_eq!(
        trace.last().copied(),
        Some((Action::Stop, PlanStatus::Reached)),
        "{trace:?}"
    );
    assert!(!trace.iter().any(|&(_, s)| s == PlanStatus::Unreachable));
    let g = centre([65, 50]);
    let d = ((end.x - g[0]).powi(2) + (end.y - g[1]).powi(2)).sqrt();
    assert!(d <= 1.0 + 0.8, "ended {d} m from the goal at {end:?}");
    assert!(end.x < 57.0 * 0.05, "outside the ring: {end:?}");
}

#[test]
fn a_goal_behind_a_wall_is_approached_from_where_it_is_seen() {
    // A wall at x = 2.5 m from y = 0 to 4 m, open above; a table just behind it
    // at x 2.6–2.9 m with the goal cell on it, 0.6 m from the agent through the
    // wall but far around it.
    let (o, e) = map(&|i, j| i == 50 && j < 80 || (52..58).contains(&i) && (18..24).contains(&j));
    let v = view(&o, &e);
    for stop in [true, false] {
        let goal = Goal {
            cells: vec![[55, 20]].into(),
            stop_on_arrival: stop,
            approach_radius: 1.0,
        };
        let mut p = planner();
        // At the wall's back, within the radius: not arrived.
        let (trace, end) = drive(&mut p, &v, agent(2.2, 1.0, 0.0), &goal, 300);
        assert_eq!(trace[0].1, PlanStatus::Planning);
        assert_eq!(trace.last().unwrap().1, PlanStatus::Reached, "{trace:?}");
        // It drove around the wall to the goal's side.
        assert!(end.x > 2.55, "stop {stop}: ended at {end:?}");
        assert!(trace.len() > 30, "{}", trace.len());
    }
}

#[test]
fn parameters_are_checked() {
    let e = navlab_plugin_api::parse_params::<PlannerParams>("fmm_planner", "stop_distance = -1.0")
        .unwrap_err();
    assert!(e.message.contains("stop_distance"), "{e}");
    let e = navlab_plugin_api::parse_params::<PlannerParams>("fmm_planner", "stop_distanse = 1.0")
        .unwrap_err();
    assert!(e.message.contains("stop_distanse"), "{e}");
    // The approach radius comes from the goal now, not from the planner.
    let e = navlab_plugin_api::parse_params::<PlannerParams>("fmm_planner", "goal_radius = 1.0")
        .unwrap_err();
    assert!(e.message.contains("goal_radius"), "{e}");
}

/// A room whose 1 m door (column 50, rows 45..65) opens and shuts every 7
/// steps, with goals inside: a table against the west wall (its radius reaches
/// past the wall, so the fallback seeds outside stay reachable with the door
/// shut), a table deep inside (cut off with the door shut, sighted and
/// fallback alike) and a cell to drive to. A planner that skips the march of a
/// field with no way to the agent plans what one that marches every field
/// plans, step for step, with both fields repaired and solved afresh; and it
/// did skip marches.
#[test]
fn a_field_cut_off_from_the_agent_plans_as_before_without_its_march() {
    let room = |open: bool| {
        move |i: usize, j: usize| {
            let walls = ((i == 50 || i == 90) && (30..=80).contains(&j))
                || ((j == 30 || j == 80) && (50..=90).contains(&i));
            let door = i == 50 && (45..65).contains(&j);
            let tables = ((52..56).contains(&i) && (70..74).contains(&j))
                || ((80..84).contains(&i) && (45..49).contains(&j));
            (walls && !(open && door)) || tables
        }
    };
    let approach = |cells: Vec<[u32; 2]>| Goal {
        cells: cells.into(),
        stop_on_arrival: true,
        approach_radius: 1.0,
    };
    let goals = [
        approach(vec![[53, 71], [54, 72]]),
        approach(vec![[81, 46], [82, 47]]),
        Goal {
            cells: vec![[70, 55]].into(),
            stop_on_arrival: false,
            approach_radius: 0.0,
        },
    ];
    for reuse_field in [true, false] {
        let params = PlannerParams {
            reuse_field,
            ..PlannerParams::default()
        };
        let mut checked = FmmPlanner::new(params.clone()).unwrap();
        let mut marched = FmmPlanner::new(params).unwrap();
        marched.check_reach = false;
        let (mut skipped, mut unreachable, mut planning) = (0, 0, 0);
        for goal in &goals {
            checked.reset(&info()).unwrap();
            marched.reset(&info()).unwrap();
            let mut a = agent(1.0, 2.5, 0.0);
            for t in 0..60 {
                let world = room((t / 7) % 2 == 1);
                let (o, e) = map(&world);
                let want = marched.plan(&view(&o, &e), &a, goal).unwrap();
                let got = checked.plan(&view(&o, &e), &a, goal).unwrap();
                assert_eq!(
                    (got.action, got.status),
                    (want.action, want.status),
                    "reuse {reuse_field}, step {t}"
                );
                // Both marches, or both skipped: `cut_off` is set alike.
                let skip = checked.cut_off[0] && reuse_field && checked.last_repair.is_none();
                skipped += usize::from(skip);
                match want.status {
                    PlanStatus::Unreachable => unreachable += 1,
                    PlanStatus::Planning => planning += 1,
                    PlanStatus::Reached => break,
                }
                step_in(&world, &mut a, want.action);
            }
        }
        assert!(
            unreachable > 5 && planning > 5,
            "{unreachable} unreachable, {planning} planning"
        );
        if reuse_field {
            assert!(skipped > 3, "{skipped} marches skipped");
        }
    }
}
