// The close-view rule of belief_search (goal_params.seen_range / seen_share: a
// region whose cells the camera has seen from within seen_range metres, at any
// step, counts as searched once seen_share of it has been, and its mass counts only
// for the unseen share) on the validation houses, with the verified stop rule, the
// retry rule and the settings val_tuning.rhai and val_retry.rhai chose. The rows
// without it (seen_range 0) are val_retry.rhai's belief rows; Neural SLAM + FBE
// (with the retry) is the reference.
// Houses: scripts/val_scenes.sh out/val-scenes
// Run: navlab --scenes out/val-scenes run scripts/experiments/val_seen.rhai --out out/val_seen

let fbe = #{ exploration: "frontier", planner: "fmm_planner", stop_rule: "verified" };
let contextual = |range, share| fbe + #{
    name: `Contextual, seen ${range} m ${share}`,
    mapper: "contextual_mapper",
    goal_policy: "belief_search",
    goal_params: #{
        threshold: 0.1, frontier_value: 1000.0, retry_after: 30,
        seen_range: range, seen_share: share,
    },
    params: #{ contextual_mapper: #{
        model: "plugins/contextual_mapper/model/rounds4/contextual.toml",
        predict_every: 4,
    } },
};
let commonsense = |range, share| fbe + #{
    name: `Commonsense, seen ${range} m ${share}`,
    mapper: "commonsense_mapper",
    goal_policy: "belief_search",
    goal_params: #{
        threshold: 0.1, frontier_value: 100.0, retry_after: 30,
        seen_range: range, seen_share: share,
    },
};

#{
    episodes: "small",
    seed: 0,
    baselines: [
        fbe + #{ name: "Neural SLAM + FBE", mapper: "semantic_mapper", goal_policy: "detected_or_frontier", goal_params: #{ retry_after: 30 } },
        contextual.call(0.0, 0.5),
        contextual.call(1.0, 0.5),
        contextual.call(1.5, 0.5),
        contextual.call(1.0, 0.25),
        commonsense.call(0.0, 0.5),
        commonsense.call(1.0, 0.5),
        commonsense.call(1.5, 0.5),
    ],
}
