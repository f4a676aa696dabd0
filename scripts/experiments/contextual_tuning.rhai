// Tuning the contextual goal policy's belief threshold — on the training houses only
// (the test houses are never used for tuning). Neural SLAM + FBE is the reference.
// Run: navlab run scripts/experiments/contextual_tuning.rhai --out out/contextual_tuning

let fbe = #{ exploration: "frontier", planner: "fmm_planner" };
let ctx = fbe + #{
    mapper: "contextual_mapper",
    goal_policy: "contextual",
    params: #{ contextual_mapper: #{ model: "plugins/contextual_mapper/model/contextual.toml" } },
};

#{
    episodes: "train",
    seed: 0,
    baselines: [
        fbe + #{ name: "Neural SLAM + FBE", mapper: "semantic_mapper", goal_policy: "detected_or_frontier" },
        ctx + #{ name: "threshold 0.4", goal_params: #{ threshold: 0.4 } },
        ctx + #{ name: "threshold 0.6", goal_params: #{ threshold: 0.6 } },
        ctx + #{ name: "threshold 0.8", goal_params: #{ threshold: 0.8 } },
    ],
}
