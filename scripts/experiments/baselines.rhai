// Random vs Neural SLAM + FBE on the unseen test houses (the paper's first two rows).
// Run: navlab run scripts/experiments/baselines.rhai --out out/baselines

let nslam = #{
    mapper: "semantic_mapper",
    exploration: "frontier",
    planner: "fmm_planner",
    goal_policy: "detected_or_frontier",
    // detected_or_frontier reads only the nearest proposal: the frontier policy
    // settles just that one (the same proposal, tie for tie; about a fifth of
    // the march).
    params: #{ frontier: #{ report: 1 } },
};

#{
    episodes: "test",
    seed: 0,
    baselines: [
        #{
            name: "Random",
            mapper: "semantic_mapper",
            exploration: "frontier",
            planner: "random_walk",
            goal_policy: "detected_or_frontier",
            params: #{ frontier: #{ report: 1 } },
        },
        nslam + #{ name: "Neural SLAM + FBE" },
    ],
}
