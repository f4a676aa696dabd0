// frontier_belief on 8 validation houses that no setting was chosen on: houses
// val_08..val_15 of `COUNT=16 scripts/val_scenes.sh out/val16-scenes` (the first 8
// are those of val_models.rhai), small-object episodes only (episode set
// `small_new`, written from the set `small` by keeping those houses). Neural SLAM +
// FBE, and the shipped learned mapper with frontier_belief 0 and 3, as in table1.rhai.
// Run: navlab --scenes out/val16-scenes run scripts/experiments/val_new_houses.rhai --out out/val_new_houses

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

#{
    episodes: "small_new",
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
    ],
}
