// Random vs Neural SLAM + FBE on the unseen test houses (the paper's first two rows).
// Run: navlab run scripts/experiments/baselines.rhai --out out/baselines

let nslam = #{
    mapper: "semantic_mapper",
    exploration: "frontier",
    planner: "fmm_planner",
    goal_policy: "detected_or_frontier",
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
        },
        nslam + #{ name: "Neural SLAM + FBE" },
    ],
}
