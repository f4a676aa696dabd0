// Tuning the belief_search goal policy — on the training houses only (the test
// houses are never used for tuning). Neural SLAM + FBE is the reference of the
// paired differences; the commonsense prior runs at four settings of the two key
// parameters (threshold: which beliefs count as a region; frontier_value: what a
// frontier is worth in belief mass, i.e. how readily the agent leaves the
// beliefs to explore). The learned mapper is not tuned here: it was trained on
// these houses, so its beliefs on them are better than on unseen houses. Everything else is at its default (scripts/goal_policies/
// belief_search.rhai lists them).
// Run: navlab run scripts/experiments/belief_tuning.rhai --episodes 40 --out out/belief_tuning

let fbe = #{ exploration: "frontier", planner: "fmm_planner" };
let prior = |threshold, frontier_value| fbe + #{
    name: `Commonsense + belief search, threshold ${threshold}, frontier value ${frontier_value}`,
    mapper: "commonsense_mapper",
    goal_policy: "belief_search",
    goal_params: #{ threshold: threshold, frontier_value: frontier_value },
};

#{
    episodes: "train",
    seed: 0,
    baselines: [
        fbe + #{ name: "Neural SLAM + FBE", mapper: "semantic_mapper", goal_policy: "detected_or_frontier" },
        prior.call(0.1, 10.0),
        prior.call(0.3, 10.0),
        prior.call(0.1, 30.0),
        prior.call(0.3, 3.0),
    ],
}
