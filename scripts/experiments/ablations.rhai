// Ablations of the contextual mapper on the unseen test houses, each row driven as
// Table 1's Contextual + FBE (table1.rhai: belief_search with the settings chosen
// on the validation houses, the verified stop rule, the retry rule): the shipped
// run at the ablations' budget first (its 4-round checkpoint, model/rounds4/; the
// reference of the paired differences), then the same network trained with the
// same budget (scripts/train_ablations.sh) but without the context
// input, with plain (unnormalised) BCE, and with uniform instead of priority
// sampling. The policy's settings are the shipped model's, not re-tuned per model:
// the question is what each training choice is worth to the system as it runs.
// Run: navlab run scripts/experiments/ablations.rhai --out out/ablations

let ctx = #{
    mapper: "contextual_mapper",
    exploration: "frontier",
    planner: "fmm_planner",
    stop_rule: "verified",
    goal_policy: "belief_search",
    // As in table1.rhai (chosen on the validation houses).
    goal_params: #{ retry_after: 30, threshold: 0.1, frontier_value: 1000.0 },
};
let model = |card| #{ contextual_mapper: #{
    model: `plugins/contextual_mapper/model/${card}`,
    predict_every: 4,
} };

#{
    episodes: "test",
    seed: 0,
    baselines: [
        ctx + #{ name: "Contextual + FBE", params: model.call("rounds4/contextual.toml") },
        ctx + #{ name: "no context input", params: model.call("ablations/no_context.toml") },
        ctx + #{ name: "plain BCE", params: model.call("ablations/plain_bce.toml") },
        ctx + #{ name: "uniform sampling", params: model.call("ablations/uniform.toml") },
    ],
}
