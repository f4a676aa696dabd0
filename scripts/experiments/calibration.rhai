// The benchmark's calibration (RESULTS.md): on the TRAINING houses, the baseline
// (Neural SLAM + FBE), both bounds (Oracle detector + FBE, Commonsense prior + FBE at
// two belief thresholds) and Random. The generator settings were chosen so that
// Neural SLAM + FBE lands in the paper's regime (small ≈ 0.43, big ≈ 0.72), and the
// commonsense threshold of table1.rhai is the better of the two here.
// Run: navlab run scripts/experiments/calibration.rhai --episodes 80 --out out/calibration
let fbe = #{ exploration: "frontier", planner: "fmm_planner" };
let nslam = fbe + #{ mapper: "semantic_mapper", goal_policy: "detected_or_frontier" };
let commonsense = fbe + #{ mapper: "commonsense_mapper", goal_policy: "contextual" };

#{
    episodes: "train",
    seed: 0,
    baselines: [
        nslam + #{ name: "Neural SLAM + FBE" },
        nslam + #{ name: "Oracle detector + FBE", detector: "perfect" },
        commonsense + #{ name: "Commonsense prior + FBE (0.1)", goal_params: #{ threshold: 0.1 } },
        commonsense + #{ name: "Commonsense prior + FBE (0.25)", goal_params: #{ threshold: 0.25 } },
        fbe + #{ name: "Random", mapper: "semantic_mapper", planner: "random_walk", goal_policy: "detected_or_frontier" },
    ],
}
