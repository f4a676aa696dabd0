// Choosing belief_search's settings for the learned contextual mapper (and the
// commonsense prior), with the verified stop rule, on validation houses: four
// houses drawn from the training houses' generator with their own seed, never
// trained on (the learned mapper saw only train_00..train_06) and never the test
// houses. One held-out training house (contextual_tuning.rhai: 40 small episodes
// of train_07) could not separate settings; these give 100 small-object episodes.
//
// The houses and episode sets (`train`: 25 big + 25 small episodes per house;
// `small`: its small-object episodes, same ids), reproducible from their seeds:
//   scripts/val_scenes.sh out/val-scenes
// Run: navlab --scenes out/val-scenes run scripts/experiments/val_tuning.rhai --out out/val_tuning

let fbe = #{ exploration: "frontier", planner: "fmm_planner", stop_rule: "verified" };
let ctx = |threshold, fv| fbe + #{
    name: `Contextual, threshold ${threshold}, frontier_value ${fv}`,
    mapper: "contextual_mapper",
    goal_policy: "belief_search",
    goal_params: #{ threshold: threshold, frontier_value: fv },
    params: #{ contextual_mapper: #{
        model: "plugins/contextual_mapper/model/rounds4/contextual.toml",
        predict_every: 4,
    } },
};
let cs = |threshold, fv| fbe + #{
    name: `Commonsense, threshold ${threshold}, frontier_value ${fv}`,
    mapper: "commonsense_mapper",
    goal_policy: "belief_search",
    goal_params: #{ threshold: threshold, frontier_value: fv },
};

#{
    episodes: "small",
    seed: 0,
    baselines: [
        fbe + #{ name: "Neural SLAM + FBE", mapper: "semantic_mapper", goal_policy: "detected_or_frontier" },
        ctx.call(0.1, 10.0),
        ctx.call(0.1, 100.0),
        ctx.call(0.1, 1000.0),
        ctx.call(0.5, 100.0),
        cs.call(0.1, 10.0),
        cs.call(0.1, 100.0),
    ],
}
