// Table 1 of "Small Object Navigation with Context Information" on the unseen test
// houses: Random, Neural SLAM + FBE and the contextual mapper + FBE, the same
// episodes (220 big-object and 220 small-object goals) for every baseline, with two
// bound rows that show how much room a method has: Oracle detector + FBE (Neural
// SLAM + FBE perceiving with the perfect detector, scenes/detectors/perfect.toml:
// the ceiling for better perception) and Commonsense prior + FBE (belief on the
// detected receptacles from object-on-receptacle counts of the training houses,
// scenes/prior.toml, driven by the learned mapper's goal policy: what context
// alone gives). Both belief rows use the belief_search goal policy, which weighs
// belief regions against frontiers by belief mass per metre of path. Neural SLAM + FBE comes first: it is the
// reference of the paired differences.
// The belief rows keep the settings the recorded figures (README, RESULTS.md) were
// measured with (frontier_value 10, belief_search's default); the settings chosen
// on the validation houses with the verified stop rule (val_tuning.rhai) are in
// table1_verified.rhai, until this table is rerun with them.
// Run: navlab run scripts/experiments/table1.rhai --out out/table1

let fbe = #{ exploration: "frontier", planner: "fmm_planner" };

#{
    episodes: "test",
    seed: 0,
    baselines: [
        fbe + #{
            name: "Neural SLAM + FBE",
            mapper: "semantic_mapper",
            goal_policy: "detected_or_frontier",
        },
        fbe + #{
            name: "Contextual + FBE",
            mapper: "contextual_mapper",
            goal_policy: "belief_search",
            // Chosen on the held-out training house (contextual_tuning.rhai).
            goal_params: #{ threshold: 0.1 },
            params: #{ contextual_mapper: #{
                model: "plugins/contextual_mapper/model/contextual.toml",
                predict_every: 4,
            } },
        },
        fbe + #{
            name: "Oracle detector + FBE",
            mapper: "semantic_mapper",
            goal_policy: "detected_or_frontier",
            detector: "perfect",
        },
        fbe + #{
            name: "Commonsense prior + FBE",
            mapper: "commonsense_mapper",
            goal_policy: "belief_search",
            // Chosen on the training houses (belief_tuning.rhai).
            goal_params: #{ threshold: 0.1 },
        },
        fbe + #{
            name: "Random",
            mapper: "semantic_mapper",
            planner: "random_walk",
            goal_policy: "detected_or_frontier",
        },
    ],
}
