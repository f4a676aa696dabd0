// Tuning the learned contextual mapper's goal policy (belief_search) — on the
// training house the network never trained on (episode set `heldout`: the
// episodes of train_07, contextual-train's --held-out house). The test houses are
// never used for tuning, and the other training houses would flatter the mapper
// (it has seen their samples). frontier_value is belief_search's default, the
// value chosen for the commonsense prior (belief_tuning.rhai); the threshold is
// tuned here because the learned map's beliefs are on their own scale (the
// size-normalised loss over-predicts, see tools/contextual_train/src/loss.rs).
// Neural SLAM + FBE and the commonsense prior at its chosen setting are the
// references.
// Run: navlab run scripts/experiments/contextual_tuning.rhai --out out/contextual_tuning

let fbe = #{ exploration: "frontier", planner: "fmm_planner" };
let ctx = |threshold| fbe + #{
    name: `Contextual + belief search, threshold ${threshold}`,
    mapper: "contextual_mapper",
    goal_policy: "belief_search",
    goal_params: #{ threshold: threshold },
    params: #{ contextual_mapper: #{
        model: "plugins/contextual_mapper/model/rounds4/contextual.toml",
        predict_every: 4,
    } },
};

#{
    episodes: "heldout",
    seed: 0,
    baselines: [
        fbe + #{ name: "Neural SLAM + FBE", mapper: "semantic_mapper", goal_policy: "detected_or_frontier" },
        fbe + #{
            name: "Commonsense + belief search, threshold 0.1",
            mapper: "commonsense_mapper",
            goal_policy: "belief_search",
            goal_params: #{ threshold: 0.1 },
        },
        ctx.call(0.1),
        ctx.call(0.3),
        ctx.call(0.6),
    ],
}
