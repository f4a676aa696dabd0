// Frontiers weighed by the belief near them (belief_search's frontier_belief), on
// the validation houses' small-object episodes (never the test houses): the
// learned mapper with Table 1's settings and frontier_belief 0 (Table 1's row),
// 3, 10 and 30 (frontier_radius 2 m), and the commonsense prior with its Table 1
// settings, 0 and 10, beside Neural SLAM + FBE. Why: on these houses a
// time-out spends about 430 of its 500 steps exploring frontiers, nearest first,
// and the belief regions the mapper sees beyond them do not steer that.
// Houses: scripts/val_scenes.sh out/val-scenes
// Run: navlab --scenes out/val-scenes run scripts/experiments/val_frontier_belief.rhai --out out/val_frontier_belief

let fbe = #{ exploration: "frontier", planner: "fmm_planner", stop_rule: "verified" };
let learned = |w| fbe + #{
    name: `Contextual, frontier_belief ${w}`,
    mapper: "contextual_mapper",
    goal_policy: "belief_search",
    goal_params: #{ threshold: 0.1, frontier_value: 1000.0, retry_after: 30, frontier_belief: w },
    params: #{ contextual_mapper: #{
        model: "plugins/contextual_mapper/model/rounds4/contextual.toml",
        predict_every: 4,
    } },
};
let commonsense = |w| fbe + #{
    name: `Commonsense, frontier_belief ${w}`,
    mapper: "commonsense_mapper",
    goal_policy: "belief_search",
    goal_params: #{ threshold: 0.1, frontier_value: 100.0, retry_after: 30, frontier_belief: w },
};

#{
    episodes: "small",
    seed: 0,
    baselines: [
        fbe + #{
            name: "Neural SLAM + FBE",
            mapper: "semantic_mapper",
            goal_policy: "detected_or_frontier",
            goal_params: #{ retry_after: 30 },
        },
        learned.call(0.0),
        learned.call(3.0),
        learned.call(10.0),
        learned.call(30.0),
        commonsense.call(0.0),
        commonsense.call(10.0),
    ],
}
