// Table 1's learned-mapper row trained on 64 generated houses instead of 8 (issue
// 10, item 5: layouts are the scarce resource, the generator is free), beside the
// rows it is compared with, on Table 1's episodes (the same set and seed, so the
// shared rows' records equal table1.rhai's). The 64-house model saw as many
// training samples and sample steps as the shipped one (21,120 samples, 4 rounds
// of priority sampling, ~12,000 sample steps); only the number of layouts differs.
// The goal policy's settings are the shipped model's (chosen on the validation
// houses for it; not re-tuned for this model, and never on these houses).
// Run: navlab run scripts/experiments/table1_64.rhai --out out/table1_64

let fbe = #{
    exploration: "frontier",
    planner: "fmm_planner",
    stop_rule: "verified",
};
let retry = #{ retry_after: 30 };
let contextual = fbe + #{
    mapper: "contextual_mapper",
    goal_policy: "belief_search",
    goal_params: retry + #{ threshold: 0.1, frontier_value: 1000.0 },
};

#{
    episodes: "test",
    seed: 0,
    baselines: [
        fbe + #{
            name: "Neural SLAM + FBE",
            mapper: "semantic_mapper",
            goal_policy: "detected_or_frontier",
            goal_params: retry,
        },
        contextual + #{
            name: "Contextual + FBE",
            params: #{ contextual_mapper: #{
                model: "plugins/contextual_mapper/model/rounds4/contextual.toml",
                predict_every: 4,
            } },
        },
        contextual + #{
            name: "Contextual + FBE (64 houses)",
            params: #{ contextual_mapper: #{
                model: "plugins/contextual_mapper/model/contextual_64.toml",
                predict_every: 4,
            } },
        },
    ],
}
