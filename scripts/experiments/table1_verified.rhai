// Table 1's belief rows with the verified stop rule and the goal-policy settings
// chosen on the validation houses (val_tuning.rhai; never the test houses), on the
// unseen test houses: the same 440 episodes and seed as table1.rhai and
// stop_rules.rhai, so the Neural SLAM + FBE rows agree with theirs record for
// record. Neural SLAM + FBE with the paper's rule comes first (the reference of the
// paired differences); `navlab report DIR --reference "Neural SLAM + FBE, verified"`
// pairs against the same-rule row.
// Run: navlab run scripts/experiments/table1_verified.rhai --out out/table1_verified

let fbe = #{ exploration: "frontier", planner: "fmm_planner" };
let verified = #{ stop_rule: "verified" };

#{
    episodes: "test",
    seed: 0,
    baselines: [
        fbe + #{
            name: "Neural SLAM + FBE",
            mapper: "semantic_mapper",
            goal_policy: "detected_or_frontier",
        },
        fbe + verified + #{
            name: "Neural SLAM + FBE, verified",
            mapper: "semantic_mapper",
            goal_policy: "detected_or_frontier",
        },
        fbe + verified + #{
            name: "Contextual + FBE, verified",
            mapper: "contextual_mapper",
            goal_policy: "belief_search",
            // Chosen on the validation houses (val_tuning.rhai).
            goal_params: #{ threshold: 0.1, frontier_value: 1000.0 },
            params: #{ contextual_mapper: #{
                model: "plugins/contextual_mapper/model/rounds4/contextual.toml",
                predict_every: 4,
            } },
        },
        fbe + verified + #{
            name: "Commonsense prior + FBE, verified",
            mapper: "commonsense_mapper",
            goal_policy: "belief_search",
            // Chosen on the validation houses (val_tuning.rhai).
            goal_params: #{ threshold: 0.1, frontier_value: 100.0 },
        },
    ],
}
