// Ablations of the contextual mapper on the unseen test houses, each row measured
// as Table 1's: the shipped model, and models trained without the context input,
// with plain (unnormalised) BCE, and with uniform instead of priority sampling.
// Run: navlab run scripts/experiments/ablations.rhai --out out/ablations

let ctx = #{
    mapper: "contextual_mapper",
    exploration: "frontier",
    planner: "fmm_planner",
    goal_policy: "contextual",
    // As in table1.rhai (chosen on the training houses).
    goal_params: #{ threshold: 0.9 },
};
let model = |file| #{ contextual_mapper: #{
    model: `plugins/contextual_mapper/model/${file}`,
    predict_every: 4,
} };

#{
    episodes: "test",
    seed: 0,
    baselines: [
        ctx + #{ name: "Contextual + FBE", params: model.call("contextual.toml") },
        ctx + #{ name: "no context input", params: model.call("ablations/no_context.toml") },
        ctx + #{ name: "plain BCE", params: model.call("ablations/plain_bce.toml") },
        ctx + #{ name: "uniform sampling", params: model.call("ablations/uniform.toml") },
    ],
}
