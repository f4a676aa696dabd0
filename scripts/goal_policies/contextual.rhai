// The contextual goal policy ("Small Object Navigation with Context Information"):
// drive to the most probable target region once its probability passes a
// threshold, else explore the nearest frontier; stop only where the detector has
// seen the target.
//
// It reads the contextual_mapper's map contract: a goal-class cell holds 1.0 once
// the detector has seen the class there, and otherwise the fused belief, which the
// mapper clamps below 1 (σ(l_max) ≈ 0.99). With the semantic_mapper (0/1 channels)
// this policy is exactly detected_or_frontier.
//
// A region that was visited (reached, or found unreachable) without the detector
// confirming the target is not visited again: its centre goes into the episode's
// memory, and any region centred within `revisit_radius` of it is skipped.
//
// params (goal_params in the experiment):
//   threshold       belief at which a predicted region is worth a visit (default 0.6)
//   seen            value at which a cell counts as seen by the detector (default 0.999)
//   revisit_radius  metres (default 1.0)
//   min_size        smallest region worth a visit, cells (default 4)
//   belief_weight   metres of extra path worth one unit of belief at a frontier:
//                   frontiers are ranked by distance − belief_weight · belief at the
//                   frontier (the prediction reaches past the explored area);
//                   0 (the default) keeps the nearest frontier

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

fn decide(state) {
    let p = state.params;
    let threshold = if "threshold" in p { p.threshold } else { 0.6 };
    let seen = if "seen" in p { p.seen } else { 0.999 };
    let radius = if "revisit_radius" in p { p.revisit_radius } else { 1.0 };
    let min_size = if "min_size" in p { p.min_size } else { 4 };
    let belief_weight = if "belief_weight" in p { p.belief_weight } else { 0.0 };

    // The belief region we were driving to is searched once we got there (or
    // could not): remember it.
    let visited = state.recall("visited");
    if visited == () {
        visited = [];
    }
    let target = state.recall("target");
    if type_of(target) == "array" && (state.reason == "reached" || state.reason == "unreachable") {
        visited.push(target);
        state.remember("visited", visited);
        state.remember("target", ());
    }

    let confirmed = state.cells_of(state.goal, seen);
    if confirmed.len() > 0 {
        return go_to(confirmed, true);
    }
    for r in state.regions_of(state.goal, threshold) {
        if r.size >= min_size && !near_any(r.x, r.y, visited, radius) {
            state.remember("target", [r.x, r.y]);
            return go_to(r.cells, false);
        }
    }
    state.remember("target", ());
    let frontiers = state.frontiers;
    if frontiers.len() > 0 {
        let best = frontiers[0];
        if belief_weight > 0.0 {
            let best_score = 1e9;
            for f in frontiers {
                let score = f.distance - belief_weight * state.prob_at(state.goal, f.x, f.y);
                if score < best_score {
                    best_score = score;
                    best = f;
                }
            }
        }
        return explore(best);
    }
    if state.step < 12 {
        return look_around();
    }
    stop()
}
