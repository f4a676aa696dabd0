// Two exploration policies with the same mapper and planner: nearest frontier (FBE)
// against a utility-ranked frontier written as a script. Tuned on training houses.
// Run: navlab run scripts/experiments/exploration.rhai --out out/exploration

let common = #{ mapper: "semantic_mapper", exploration: "frontier", planner: "fmm_planner" };

#{
    episodes: "train",
    baselines: [
        common + #{ name: "nearest frontier", goal_policy: "detected_or_frontier" },
        common + #{ name: "utility frontier", goal_policy: "utility_frontier", goal_params: #{ size_weight: 0.05 } },
    ],
}
