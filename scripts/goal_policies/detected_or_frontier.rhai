// The SemExp / FBE goal policy: go to the target once the map shows it, else explore
// the nearest frontier.
//
// params (goal_params in the experiment):
//   threshold  map value at which a cell counts as the target (default 0.5; the
//              semantic_mapper's channels are 0 or 1)

fn decide(state) {
    let threshold = if "threshold" in state.params { state.params.threshold } else { 0.5 };
    let target = state.cells_of(state.goal, threshold);
    if target.len() > 0 {
        return go_to(target, true);
    }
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
