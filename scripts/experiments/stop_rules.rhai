// The two stop rules side by side on the unseen test houses: Neural SLAM + FBE
// with the paper's rule (the reference of the paired differences) and every
// detector-driven baseline of table1.rhai with the verified rule (runtime::stop_rule:
// before STOP, face the claimed cells and re-detect the goal there, else reject
// them and decide again). The paper's-rule rows of the same baselines are the
// rows of table1.rhai; both experiments share the episodes and the seed, so the
// Neural SLAM + FBE rows agree record for record. The rule has no setting to tune
// (its radii are fixed in runtime::stop_rule); on training houses
// (`--episodes 20` of a copy with episodes "train") it turned 14 wrong stops of
// Neural SLAM + FBE into 2 and left the perfect detector's records unchanged.
// Run: navlab run scripts/experiments/stop_rules.rhai --out out/stop_rules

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
            goal_params: #{ threshold: 0.1 },
            params: #{ contextual_mapper: #{
                model: "plugins/contextual_mapper/model/rounds4/contextual.toml",
                predict_every: 4,
            } },
        },
        fbe + verified + #{
            name: "Oracle detector + FBE, verified",
            mapper: "semantic_mapper",
            goal_policy: "detected_or_frontier",
            detector: "perfect",
        },
        fbe + verified + #{
            name: "Commonsense prior + FBE, verified",
            mapper: "commonsense_mapper",
            goal_policy: "belief_search",
            goal_params: #{ threshold: 0.1 },
        },
        fbe + verified + #{
            name: "Random, verified",
            mapper: "semantic_mapper",
            planner: "random_walk",
            goal_policy: "detected_or_frontier",
        },
    ],
}
