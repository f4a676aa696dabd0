// frontier_value for the learned mapper again, on the 16 validation houses with the
// planner fix (the value in table1.rhai, 1,000, was chosen on the first 4 houses
// before it, where 100 gave the same success: val_tuning.rhai). Small-object
// episodes of all 16 houses (episode set `small` of
// `COUNT=16 scripts/val_scenes.sh out/val16-scenes`): Neural SLAM + FBE, and the
// shipped learned mapper as in table1.rhai with frontier_value 1,000 and 100.
// Run: navlab --scenes out/val16-scenes run scripts/experiments/val16_frontier_value.rhai --out out/val16_fv

let fbe = #{ exploration: "frontier", planner: "fmm_planner", stop_rule: "verified" };
let learned = |fv| fbe + #{
    name: `Contextual, frontier_value ${fv}`,
    mapper: "contextual_mapper",
    goal_policy: "belief_search",
    goal_params: #{ threshold: 0.1, frontier_value: fv, retry_after: 30 },
    params: #{ contextual_mapper: #{
        model: "plugins/contextual_mapper/model/rounds4/contextual.toml",
        predict_every: 4,
    } },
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
        learned.call(1000.0),
        learned.call(100.0),
    ],
}
