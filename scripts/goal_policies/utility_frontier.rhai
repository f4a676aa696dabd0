// An exploration policy written purely as a script: rank frontiers by a utility
// that trades the frontier's size (how much unknown space it borders) against its
// geodesic distance, instead of taking the nearest one. Changing `size_weight`
// or the formula below changes how the agent explores, with no recompiling.
//
// params (goal_params in the experiment):
//   threshold    map value at which a cell counts as the target (default 0.5)
//   size_weight  metres of detour one frontier cell is worth (default 0.05)

fn utility(f, size_weight) {
    size_weight * f.size - f.distance
}

fn decide(state) {
    let p = state.params;
    let threshold = if "threshold" in p { p.threshold } else { 0.5 };
    let size_weight = if "size_weight" in p { p.size_weight } else { 0.05 };
    let target = state.cells_of(state.goal, threshold);
    if target.len() > 0 {
        return go_to(target, true);
    }
    let fs = state.frontiers;
    if fs.len() == 0 {
        return if state.step < 12 { look_around() } else { stop() };
    }
    let best = fs[0];
    let best_u = utility(best, size_weight);
    for f in fs {
        let u = utility(f, size_weight);
        if u > best_u {
            best = f;
            best_u = u;
        }
    }
    explore(best)
}
