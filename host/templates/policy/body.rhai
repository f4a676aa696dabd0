// Go to the goal once the map shows it (a cell of its channel at or above
// goal_params.threshold, default 0.5), else explore the nearest frontier.
fn decide(state) {
    let threshold = if "threshold" in state.params { state.params.threshold } else { 0.5 };
    let target = state.cells_of(state.goal, threshold);
    if target.len() > 0 {
        return go_to(target, true);
    }
    if state.frontiers.len() > 0 {
        return explore(state.frontiers[0]);
    }
    // Nothing to explore yet (the start facing a wall, say): turn and look.
    if state.step < 12 {
        return look_around();
    }
    stop()
}
