// table1_verified.rhai's rows with the retry rule (goal_params.retry_after = 30,
// chosen on the validation houses by val_retry.rhai; the same value for every
// policy) on the unseen test houses, beside Neural SLAM + FBE with the verified rule
// and without it (the reference of the paired differences; its records equal
// table1_verified.rhai's). Same 440 episodes and seed as Table 1.
// Run: navlab run scripts/experiments/table1_retry.rhai --out out/table1_retry

let fbe = #{ exploration: "frontier", planner: "fmm_planner", stop_rule: "verified" };

#{
    episodes: "test",
    seed: 0,
    baselines: [
        fbe + #{
            name: "Neural SLAM + FBE, verified",
            mapper: "semantic_mapper",
            goal_policy: "detected_or_frontier",
        },
        fbe + #{
            name: "Neural SLAM + FBE, verified, retry",
            mapper: "semantic_mapper",
            goal_policy: "detected_or_frontier",
            goal_params: #{ retry_after: 30 },
        },
        fbe + #{
            name: "Contextual + FBE, verified, retry",
            mapper: "contextual_mapper",
            goal_policy: "belief_search",
            goal_params: #{ threshold: 0.1, frontier_value: 1000.0, retry_after: 30 },
            params: #{ contextual_mapper: #{
                model: "plugins/contextual_mapper/model/rounds4/contextual.toml",
                predict_every: 4,
            } },
        },
        fbe + #{
            name: "Commonsense prior + FBE, verified, retry",
            mapper: "commonsense_mapper",
            goal_policy: "belief_search",
            goal_params: #{ threshold: 0.1, frontier_value: 100.0, retry_after: 30 },
        },
    ],
}
