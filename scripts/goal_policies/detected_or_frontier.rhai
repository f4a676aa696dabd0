// The SemExp / FBE goal policy: go to the target once the map shows it, else explore
// the nearest frontier.
//
// params (goal_params in the experiment):
//   threshold    map value at which a cell counts as the target (default 0.5; the
//                semantic_mapper's channels are 0 or 1)
//   retry_after  steps for which target cells the planner found unreachable are set
//                aside while frontiers are left (default 0: never — the policy as
//                published goes back to them at once, which can spend the rest of
//                an episode on a target seen through a gap the map later closed;
//                exploring meanwhile can open the way round)

// Whether the target is set aside: the planner found it unreachable less than
// `retry_after` steps ago (belief_search.rhai has the same rule for its confirmed
// cells).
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
    let threshold = if "threshold" in p { p.threshold } else { 0.5 };
    let retry_after = if "retry_after" in p { p.retry_after } else { 0 };
    if type_of(retry_after) == "f64" {
        retry_after = retry_after.to_int();
    }
    let target = state.cells_of(state.goal, threshold);
    let aside = set_aside(state, retry_after);
    if target.len() > 0 && !(aside && state.frontiers.len() > 0) {
        state.remember("goal_kind", "target");
        return go_to(target, true);
    }
    state.remember("goal_kind", ());
    if state.frontiers.len() > 0 {
        // Proposals come nearest first (geodesic distance from the agent).
        return explore(state.frontiers[0]);
    }
    // Nothing to explore yet at the start (facing a wall, say): turn and look.
    if state.step < 12 {
        return look_around();
    }
    // Nothing left to explore and no target seen: give up here.
    stop()
}
