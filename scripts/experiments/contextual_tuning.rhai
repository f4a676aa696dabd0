// Tuning the contextual goal policy and the mapper's prediction rate — on the
// training houses only (the test houses are never used for tuning). Neural SLAM +
// FBE is the reference.
// Run: navlab run scripts/experiments/contextual_tuning.rhai --episodes 40 --out out/contextual_tuning

let fbe = #{ exploration: "frontier", planner: "fmm_planner" };
let ctx = |threshold, every, w| fbe + #{
    name: `threshold ${threshold}, predict every ${every}, belief weight ${w}`,
    mapper: "contextual_mapper",
    goal_policy: "contextual",
    goal_params: #{ threshold: threshold, belief_weight: w },
    params: #{ contextual_mapper: #{ predict_every: every } },
};

#{
    episodes: "train",
    seed: 0,
    baselines: [
        fbe + #{ name: "Neural SLAM + FBE", mapper: "semantic_mapper", goal_policy: "detected_or_frontier" },
        ctx.call(0.6, 1, 0.0),
        ctx.call(0.9, 1, 0.0),
        ctx.call(0.6, 4, 0.0),
        ctx.call(0.9, 4, 0.0),
        ctx.call(0.9, 4, 3.0),
        ctx.call(0.9, 4, 8.0),
    ],
}
