//! The planner's parameters and their checks.

use navlab_plugin_api::Params;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlannerParams {
    /// Obstacle dilation, cells.
    pub obstacle_dilation: u32,
    /// Approach and stop goals are reached within this geodesic distance, metres.
    pub stop_distance: f64,
    /// Explore goals are reached within this geodesic distance, metres.
    pub arrive_distance: f64,
    /// Extra cells around the planning window.
    pub window_margin: u32,
    /// Repair the last step's distance field (`Fmm::repair_near`: the same field
    /// as a fresh solve, bit for bit) instead of solving afresh every step.
    pub reuse_field: bool,
}

impl Default for PlannerParams {
    fn default() -> Self {
        PlannerParams {
            obstacle_dilation: 3,
            stop_distance: 0.8,
            arrive_distance: 0.4,
            window_margin: 20,
            reuse_field: true,
        }
    }
}

impl Params for PlannerParams {
    const DOCS: &'static [(&'static str, &'static str, &'static str)] = &[
        (
            "obstacle_dilation",
            "integer",
            "obstacle dilation in cells (SemExp: disk(3))",
        ),
        (
            "stop_distance",
            "float",
            "approach and stop goals are reached within this geodesic distance, metres",
        ),
        (
            "arrive_distance",
            "float",
            "other goals (frontiers, approach_radius 0) are reached within this geodesic distance, metres",
        ),
        (
            "window_margin",
            "integer",
            "cells of margin around the planning window",
        ),
        (
            "reuse_field",
            "bool",
            "repair the last step's distance field instead of solving afresh (the same field either way)",
        ),
    ];
    fn check(&self) -> Result<(), String> {
        let nonneg = |n: &str, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(format!("{n} must be a number >= 0, got {v}"))
            }
        };
        nonneg("stop_distance", self.stop_distance)?;
        nonneg("arrive_distance", self.arrive_distance)?;
        if self.obstacle_dilation > 20 {
            return Err(format!(
                "obstacle_dilation must be at most 20 cells, got {}",
                self.obstacle_dilation
            ));
        }
        Ok(())
    }
}
