// Table 1 of "Small Object Navigation with Context Information" on the unseen test
// houses: Random, Neural SLAM + FBE and the contextual mapper + FBE (the shipped
// model, trained on the 8 training houses, and the same network trained on 64
// generated houses, scripts/train64_scenes.sh), the same episodes (220 big-object
// and 220 small-object goals) for every baseline, with two
// bound rows that show how much room a method has: Oracle detector + FBE (Neural
// SLAM + FBE perceiving with the perfect detector, scenes/detectors/perfect.toml:
// the ceiling for better perception) and Commonsense prior + FBE (belief on the
// detected receptacles from object-on-receptacle counts of the training houses,
// scenes/prior.toml, driven by the learned mapper's goal policy: what context
// alone gives). Both belief rows use the belief_search goal policy, which weighs
// belief regions against frontiers by belief mass per metre of path.
//
// One stop rule and one retry rule for every baseline: the verified rule
// (runtime::stop_rule: re-detect the target from close range before STOP) and
// goal_params.retry_after = 30 (target cells found unreachable are set aside for 30
// steps while frontiers are left). The two "paper's stop rule" rows are the same
// baselines stopping at the first detection, as the paper does.
// Every setting was chosen on validation houses (val_tuning.rhai, val_retry.rhai,
// val_models.rhai, val_new_houses.rhai), never on these.
// Neural SLAM + FBE comes first: it is the reference of the paired differences.
// Run: navlab run scripts/experiments/table1.rhai --out out/table1

let fbe = #{
    exploration: "frontier",
    planner: "fmm_planner",
    stop_rule: "verified",
};
let retry = #{ retry_after: 30 };
let nslam = fbe + #{
    name: "Neural SLAM + FBE",
    mapper: "semantic_mapper",
    goal_policy: "detected_or_frontier",
    goal_params: retry,
    // detected_or_frontier reads only the nearest proposal: the frontier policy
    // settles just that one (the same proposal, tie for tie; about a fifth of
    // the march).
    params: #{ frontier: #{ report: 1 } },
};
let model = |card| #{ contextual_mapper: #{
    model: `plugins/contextual_mapper/model/${card}`,
    predict_every: 4,
} };
let contextual = fbe + #{
    name: "Contextual + FBE",
    mapper: "contextual_mapper",
    goal_policy: "belief_search",
    // Chosen on the validation houses (val_tuning.rhai, val_retry.rhai).
    // frontier_belief stays 0 (off): +0.07 on the first 8 validation houses
    // (val_models.rhai), −0.01 on 8 more (val_new_houses.rhai), +0.03 [−0.03, 0.08]
    // over all 16 — no gain, as seen_range and min_size.
    goal_params: retry + #{ threshold: 0.1, frontier_value: 1000.0 },
    params: model.call("contextual.toml"),
};
let paper = #{ stop_rule: "paper" };

#{
    episodes: "test",
    seed: 0,
    baselines: [
        nslam,
        contextual,
        // The same network, budget and policy settings; 64 training layouts.
        contextual + #{
            name: "Contextual + FBE (64 houses)",
            params: model.call("contextual_64.toml"),
        },
        // Neural SLAM + FBE perceiving with the perfect detector.
        nslam + #{ name: "Oracle detector + FBE", detector: "perfect" },
        fbe + #{
            name: "Commonsense prior + FBE",
            mapper: "commonsense_mapper",
            goal_policy: "belief_search",
            // Chosen on the validation houses (val_tuning.rhai, val_retry.rhai).
            goal_params: retry + #{ threshold: 0.1, frontier_value: 100.0 },
        },
        // Neural SLAM + FBE's map and policy, driven by a random walk.
        nslam + #{ name: "Random", planner: "random_walk" },
        nslam + paper + #{ name: "Neural SLAM + FBE, paper's stop rule" },
        contextual + paper + #{ name: "Contextual + FBE, paper's stop rule" },
    ],
}
