// Choosing between trained models on validation episodes, not on held-out AP: the
// shipped model, the 64-house model and the uniform-sampling and no-context
// ablations (ablations.rhai: equal held-out AP can differ in episodes), each driven
// as Table 1's Contextual + FBE, beside Neural SLAM + FBE and the commonsense prior
// as in Table 1, and both with frontier_belief 3 (the learned mapper's best in
// val_frontier_belief.rhai, within noise there), on the small-object episodes of
// the validation houses (never the test houses).
// Houses (8: the 4 of the other validation scripts and 4 more):
//   COUNT=8 scripts/val_scenes.sh out/val8-scenes
// Run: navlab --scenes out/val8-scenes run scripts/experiments/val_models.rhai --out out/val8_models

let fbe = #{ exploration: "frontier", planner: "fmm_planner", stop_rule: "verified" };
let contextual = |name, card| fbe + #{
    name: name,
    mapper: "contextual_mapper",
    goal_policy: "belief_search",
    goal_params: #{ threshold: 0.1, frontier_value: 1000.0, retry_after: 30 },
    params: #{ contextual_mapper: #{
        model: `plugins/contextual_mapper/model/${card}`,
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
        contextual.call("Contextual + FBE", "rounds4/contextual.toml"),
        contextual.call("Contextual + FBE (64 houses)", "contextual_64.toml"),
        contextual.call("uniform sampling", "ablations/uniform.toml"),
        contextual.call("no context input", "ablations/no_context.toml"),
        fbe + #{
            name: "Commonsense prior + FBE",
            mapper: "commonsense_mapper",
            goal_policy: "belief_search",
            goal_params: #{ threshold: 0.1, frontier_value: 100.0, retry_after: 30 },
        },
        fbe + #{
            name: "Commonsense prior + FBE, frontier_belief 3",
            mapper: "commonsense_mapper",
            goal_policy: "belief_search",
            goal_params: #{ threshold: 0.1, frontier_value: 100.0, retry_after: 30, frontier_belief: 3.0 },
        },
        contextual.call("Contextual + FBE", "rounds4/contextual.toml") + #{
            name: "Contextual + FBE, frontier_belief 3",
            goal_params: #{ threshold: 0.1, frontier_value: 1000.0, retry_after: 30, frontier_belief: 3.0 },
        },
    ],
}
