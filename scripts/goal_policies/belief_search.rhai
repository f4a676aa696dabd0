// Belief search: a goal policy that spends path length where the probabilistic map
// expects the target ("the probabilistic map guides the agent towards more
// promising areas").
//
// What it does, every decision:
//  (a) Cells the detector has confirmed (goal channel >= `seen`) are the only goal
//      it stops at: go_to(cells, true).
//  (b) Otherwise every unsearched belief region (state.belief_regions: cells at or
//      above `threshold`, at least `min_size` cells) is scored by its expected gain
//      per metre, mass / (distance + d0) — mass is the sum of the belief over the
//      region's cells, distance the geodesic path length to the nearest place it
//      can be seen from within `view_radius` — and every frontier by
//      frontier_value / (frontier.distance + d0), where with `frontier_belief`
//      > 0 a frontier's value also counts the unsearched belief mass near it
//      (regions not reachable yet included). The best is the next goal: a
//      region is approached with go_to(region.cells, false, view_radius), then
//      faced with look_at(region.x, region.y), so that the camera looks at it from
//      within detection range; a frontier is explored.
//  (c) A region counts as searched once it has been faced from within the view
//      radius (or its approach was found unreachable), and also when the agent
//      happens to be within the view radius of its centre looking at it (bearing
//      within a quarter of the field of view). Searched centres are kept in the
//      episode's memory ("searched"); a region centred within `revisit_radius` of
//      one is never targeted again. With `seen_range` > 0, what the camera has
//      seen counts too, at every step and not only at decisions: a region of which
//      a share of at least `seen_share` has been seen from within `seen_range`
//      metres (state.seen_within) is searched, and a region's mass counts only
//      for its unseen share — a table passed at arm's length on the way to a
//      frontier is not driven back to.
//  (d) With flat beliefs (no region at or above `threshold`) this is frontier
//      exploration, nearest first. When no frontier is left, the remaining
//      regions down to `last_threshold` are searched the same way before giving
//      up with stop().
//
// Why: the contextual policy drives to the single most probable region above a
// threshold, however far, and otherwise to the nearest frontier, so the beliefs
// of the learned and commonsense mappers (mostly on receptacles, well below 1)
// hardly change where the agent goes. Weighing belief mass against path length
// makes a near table with some belief worth more than a far one with a little
// more, and a frontier worth more than a far, weak region.
//
// With the semantic_mapper (channels 0 or 1) there are no regions below 1.0, so
// this is detected_or_frontier: go to a detected target, else the nearest
// frontier, else look around for the first 12 steps, then stop.
//
// params (goal_params in the experiment), with defaults:
//   threshold       belief at which a cell belongs to a region worth a search (0.3)
//   min_size        smallest region worth a search, cells (4)
//   seen            value at which a cell counts as seen by the detector (0.999)
//   frontier_value  what a frontier is worth, in belief mass (sum of belief over
//                   cells; a 0.25 m² table top is 100 cells of 5 cm) (10.0)
//   d0              metres added to every distance, so that the nearest options do
//                   not win by their distance alone (2.0)
//   view_radius     metres from a region at which it is looked at (1.0)
//   revisit_radius  metres: a region centred this close to a searched centre is
//                   not searched again (1.0)
//   last_threshold  the threshold of the last search, when no frontier is left
//                   (0.02)
//   seen_range      metres: a region's cells seen from this close count as
//                   searched (0: only the places faced count, the old rule) (0.0)
//   seen_share      the share of a region's cells seen from within seen_range at
//                   which the whole region counts as searched (0.5)
//   frontier_belief what a unit of belief mass near a frontier adds to its value:
//                   a frontier is worth frontier_value + frontier_belief x the
//                   unsearched belief mass of the regions (reachable or not)
//                   within frontier_radius of it (0: frontiers are alike) (0.0)
//   frontier_radius metres around a frontier whose regions count for it (2.0)
//   retry_after     steps for which confirmed cells the planner found unreachable
//                   are set aside for the frontiers and regions (0: never; the
//                   same rule as detected_or_frontier.rhai's) (0)

// A number parameter as a float (an experiment may write 1 for 1.0).
fn param(p, key, fallback) {
    let v = if key in p { p[key] } else { fallback };
    if type_of(v) == "i64" { v.to_float() } else { v }
}

// Called by the runtime once per episode: only with seen_range > 0 does decide ask
// state.seen_within, so only then is the camera's close view recorded (it costs a
// projection of every frame).
fn uses_seen_within(p) {
    param(p, "seen_range", 0.0) > 0.0
}

fn near_any(x, y, places, r) {
    for q in places {
        let dx = q[0] - x;
        let dy = q[1] - y;
        if dx * dx + dy * dy < r * r {
            return true;
        }
    }
    false
}

// Whether the agent, where it stands, is looking at (x, y) from within `r` metres.
fn in_view(state, x, y, r) {
    let dx = x - state.x;
    let dy = y - state.y;
    if dx * dx + dy * dy > r * r {
        return false;
    }
    let b = atan(dy, dx) - state.yaw;
    let pi = 3.141592653589793;
    while b > pi { b -= 2.0 * pi; }
    while b < -pi { b += 2.0 * pi; }
    let tol = state.hfov / 4.0 * pi / 180.0;
    b <= tol && b >= -tol
}

// The unsearched, reachable regions at `threshold`, each as [score, region];
// regions the agent is looking at from within `view_radius` are added to
// `searched` (which is why it is passed in and returned). `close` is
// [seen_range, seen_share] (see the header).
fn candidates(state, threshold, min_size, view_radius, revisit_radius, d0, close, searched) {
    let out = [];
    // Every unsearched region as [x, y, mass], reachable or not: what the
    // frontiers near it promise (frontier_belief).
    let places = [];
    for r in state.belief_regions(state.goal, threshold, view_radius, min_size) {
        if near_any(r.x, r.y, searched, revisit_radius) {
            continue;
        }
        if r.distance == () {
            // Not reachable yet (behind a frontier, say): no goal of its own.
            places.push([r.x, r.y, r.mass]);
            continue;
        }
        if in_view(state, r.x, r.y, view_radius) {
            searched.push([r.x, r.y]);
            continue;
        }
        let unseen = 1.0;
        if close[0] > 0.0 {
            let share = state.seen_within(r.cells, close[0]);
            if share >= close[1] {
                continue;
            }
            unseen = 1.0 - share;
        }
        out.push([r.mass * unseen / (r.distance + d0), r]);
        places.push([r.x, r.y, r.mass]);
    }
    [out, searched, places]
}

// The unsearched belief mass of `places` ([x, y, mass]) within `r` metres of (x, y).
fn mass_near(x, y, places, r) {
    let m = 0.0;
    for q in places {
        let dx = q[0] - x;
        let dy = q[1] - y;
        if dx * dx + dy * dy < r * r {
            m += q[2];
        }
    }
    m
}

fn go_to_region(state, r, view_radius) {
    state.remember("target", [r.x, r.y]);
    state.remember("phase", "approach");
    go_to(r.cells, false, view_radius)
}

// The confirmed cells as the goal that stops; remembered as such for the retry rule.
fn go_to_confirmed(state, cells) {
    state.remember("target", ());
    state.remember("goal_kind", "target");
    go_to(cells, true)
}

// Whether the confirmed cells are set aside: the planner found them unreachable
// less than `retry_after` steps ago (detected_or_frontier.rhai's rule).
fn set_aside(state, retry_after) {
    if retry_after <= 0 {
        return false;
    }
    if state.reason == "unreachable" && state.recall("goal_kind") == "target" {
        state.remember("unreachable_at", state.step);
    }
    let at = state.recall("unreachable_at");
    at != () && state.step - at < retry_after
}

fn decide(state) {
    let p = state.params;
    let threshold = param(p, "threshold", 0.3);
    let min_size = param(p, "min_size", 4).to_int();
    let seen = param(p, "seen", 0.999);
    let frontier_value = param(p, "frontier_value", 10.0);
    let d0 = param(p, "d0", 2.0);
    let view_radius = param(p, "view_radius", 1.0);
    let revisit_radius = param(p, "revisit_radius", 1.0);
    let last_threshold = param(p, "last_threshold", 0.02);
    let retry_after = param(p, "retry_after", 0).to_int();
    let close = [param(p, "seen_range", 0.0), param(p, "seen_share", 0.5)];
    let frontier_belief = param(p, "frontier_belief", 0.0);
    let frontier_radius = param(p, "frontier_radius", 2.0);
    let aside = set_aside(state, retry_after);

    let searched = state.recall("searched");
    if searched == () {
        searched = [];
    }
    // The region we were after: arrived (face it next), faced or unreachable
    // (searched), or interrupted by a periodic decision while facing (go on).
    let target = state.recall("target");
    let phase = state.recall("phase");
    let face = false;
    if type_of(target) == "array" {
        if phase == "approach" && state.reason == "reached" {
            face = true;
        } else if phase == "approach" && state.reason == "unreachable" {
            searched.push(target);
        } else if phase == "face" && state.reason == "periodic" {
            face = true;
        } else if phase == "face" {
            // "faced", or the look was cut short by a busy step: looked at.
            searched.push(target);
        }
    }
    state.remember("searched", searched);

    // (a) The detector has seen the target: the only goal that stops (unless the
    // planner just found it unreachable: then (b) first, and back to it at the end).
    let confirmed = state.cells_of(state.goal, seen);
    if confirmed.len() > 0 && !aside {
        return go_to_confirmed(state, confirmed);
    }
    state.remember("goal_kind", ());
    if face {
        state.remember("phase", "face");
        return look_at(target[0], target[1]);
    }
    state.remember("target", ());
    state.remember("phase", ());

    // (b) The best of the regions and the frontiers, by gain per metre.
    let c = candidates(state, threshold, min_size, view_radius, revisit_radius, d0, close, searched);
    let regions = c[0];
    searched = c[1];
    state.remember("searched", searched);
    let best = ();
    let best_score = -1.0;
    for e in regions {
        if e[0] > best_score {
            best_score = e[0];
            best = e[1];
        }
    }
    // What a frontier promises: frontier_value, plus (with frontier_belief > 0)
    // the unsearched belief mass of the regions within frontier_radius of it,
    // reachable or not — a half-seen counter in the next room pulls the
    // exploration there (the map "guides the agent towards more promising areas").
    let places = c[2];
    let frontiers = state.frontiers;
    let best_frontier = ();
    for f in frontiers {
        let v = frontier_value;
        if frontier_belief > 0.0 {
            v += frontier_belief * mass_near(f.x, f.y, places, frontier_radius);
        }
        let s = v / (f.distance + d0);
        if s > best_score {
            best_score = s;
            best_frontier = f;
        }
    }
    if best_frontier != () {
        return explore(best_frontier);
    }
    if best != () {
        return go_to_region(state, best, view_radius);
    }

    // (d) No frontier left: the remaining regions at the last threshold (not
    // while confirmed cells are only set aside: those come first).
    if frontiers.len() == 0 && confirmed.len() == 0 {
        let c = candidates(state, last_threshold, min_size, view_radius, revisit_radius, d0, close, searched);
        state.remember("searched", c[1]);
        let best_score = -1.0;
        for e in c[0] {
            if e[0] > best_score {
                best_score = e[0];
                best = e[1];
            }
        }
        if best != () {
            return go_to_region(state, best, view_radius);
        }
    }
    // The confirmed cells set aside, and nothing else to do: try them again.
    if confirmed.len() > 0 {
        return go_to_confirmed(state, confirmed);
    }
    // Nothing to explore yet at the start (facing a wall, say): turn and look.
    if state.step < 12 {
        return look_around();
    }
    stop()
}
