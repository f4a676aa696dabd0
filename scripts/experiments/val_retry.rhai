// The retry rule of the goal policies (goal_params.retry_after: target cells the
// planner found unreachable are set aside for that many steps while frontiers are
// left, instead of being tried again at once), on the validation houses, with the
// verified stop rule and the settings val_tuning.rhai chose. The same value for
// every policy; rows without it are val_tuning.rhai's.
// Houses: scripts/val_scenes.sh out/val-scenes
// Run: navlab --scenes out/val-scenes run scripts/experiments/val_retry.rhai --out out/val_retry

let fbe = #{ exploration: "frontier", planner: "fmm_planner", stop_rule: "verified" };
let nslam = |retry| fbe + #{
    name: `Neural SLAM + FBE, retry_after ${retry}`,
    mapper: "semantic_mapper",
    goal_policy: "detected_or_frontier",
    goal_params: #{ retry_after: retry },
};

#{
    episodes: "small",
    seed: 0,
    baselines: [
        nslam.call(30),
        nslam.call(100),
        fbe + #{
            name: "Contextual, retry_after 30",
            mapper: "contextual_mapper",
            goal_policy: "belief_search",
            goal_params: #{ threshold: 0.1, frontier_value: 1000.0, retry_after: 30 },
            params: #{ contextual_mapper: #{
                model: "plugins/contextual_mapper/model/rounds4/contextual.toml",
                predict_every: 4,
            } },
        },
        fbe + #{
            name: "Commonsense, retry_after 30",
            mapper: "commonsense_mapper",
            goal_policy: "belief_search",
            goal_params: #{ threshold: 0.1, frontier_value: 100.0, retry_after: 30 },
        },
    ],
}
