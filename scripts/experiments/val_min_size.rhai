// The smallest belief region worth a search (belief_search's goal_params.min_size,
// cells) on the validation houses, with the verified stop rule, the retry rule and
// the settings val_tuning.rhai and val_retry.rhai chose. Why: in Table 1 the
// learned model's failed small episodes set 21 approach goals each (the
// commonsense prior's 3.9) and spent a third of their steps on them, about seven
// steps per region — many small fragments of belief, each searched on its own.
// min_size 4 (0.01 m² at 5 cm cells) is the default the settings were chosen with.
// Houses: scripts/val_scenes.sh out/val-scenes
// Run: navlab --scenes out/val-scenes run scripts/experiments/val_min_size.rhai --out out/val_min_size

let fbe = #{ exploration: "frontier", planner: "fmm_planner", stop_rule: "verified" };
let contextual = |min_size| fbe + #{
    name: `Contextual, min_size ${min_size}`,
    mapper: "contextual_mapper",
    goal_policy: "belief_search",
    goal_params: #{
        threshold: 0.1, frontier_value: 1000.0, retry_after: 30, min_size: min_size,
    },
    params: #{ contextual_mapper: #{
        model: "plugins/contextual_mapper/model/rounds4/contextual.toml",
        predict_every: 4,
    } },
};
let commonsense = |min_size| fbe + #{
    name: `Commonsense, min_size ${min_size}`,
    mapper: "commonsense_mapper",
    goal_policy: "belief_search",
    goal_params: #{
        threshold: 0.1, frontier_value: 100.0, retry_after: 30, min_size: min_size,
    },
};

#{
    episodes: "small",
    seed: 0,
    baselines: [
        fbe + #{ name: "Neural SLAM + FBE", mapper: "semantic_mapper", goal_policy: "detected_or_frontier", goal_params: #{ retry_after: 30 } },
        contextual.call(4),
        contextual.call(25),
        contextual.call(100),
        commonsense.call(4),
        commonsense.call(25),
        commonsense.call(100),
    ],
}
