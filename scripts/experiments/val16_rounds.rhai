// The shipped model after 21 priority-sampling rounds (3 epochs over the cache)
// against its own 4-round checkpoint (model/rounds4/, shipped until 2026-12-22), on
// the small-object episodes of the 16 validation houses (episode set `small` of
// `COUNT=16 scripts/val_scenes.sh out/val16-scenes`; never the test houses), both
// driven as table1.rhai's Contextual + FBE, beside Neural SLAM + FBE.
// Run: navlab --scenes out/val16-scenes run scripts/experiments/val16_rounds.rhai --out out/val16_rounds

let fbe = #{ exploration: "frontier", planner: "fmm_planner", stop_rule: "verified" };
let learned = |name, card| fbe + #{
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
        learned.call("Contextual + FBE (4 rounds)", "rounds4/contextual.toml"),
        learned.call("Contextual + FBE", "contextual.toml"),
    ],
}
