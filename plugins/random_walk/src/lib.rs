//! `random_walk` — the Random row of the paper's table: a planner that ignores the
//! map and the goal and draws each action uniformly from {forward, left, right},
//! calling STOP with probability 0.002 per step — about once per 500-step episode:
//! a random agent that never stopped could never succeed, one that stopped often
//! would end every episode at once.

use navlab_plugin_api::{
    export_plugin, Action, AgentState, Component, EpisodeInfo, Goal, MapView, Params, Plan,
    PlanStatus, Planner, PluginError,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RandomParams {
    /// Probability of STOP at each step.
    pub stop_probability: f64,
    /// Weight of forward relative to each turn.
    pub forward_weight: f64,
}

impl Default for RandomParams {
    fn default() -> Self {
        RandomParams {
            stop_probability: 0.002,
            forward_weight: 2.0,
        }
    }
}

impl Params for RandomParams {
    const DOCS: &'static [(&'static str, &'static str, &'static str)] = &[
        (
            "stop_probability",
            "float",
            "probability of calling STOP at each step",
        ),
        (
            "forward_weight",
            "float",
            "weight of MoveForward relative to each turn",
        ),
    ];
    fn check(&self) -> Result<(), String> {
        if !(0.0..=1.0).contains(&self.stop_probability) {
            return Err(format!(
                "stop_probability must be in [0, 1], got {}",
                self.stop_probability
            ));
        }
        if !(self.forward_weight.is_finite() && self.forward_weight >= 0.0) {
            return Err(format!(
                "forward_weight must be >= 0, got {}",
                self.forward_weight
            ));
        }
        Ok(())
    }
}

pub struct RandomWalk {
    params: RandomParams,
    rng: ChaCha8Rng,
}

impl Component for RandomWalk {
    type Params = RandomParams;
    const NAME: &'static str = "random_walk";
    const DESCRIPTION: &'static str = "uniformly random actions, STOP with a small probability";
    fn new(params: RandomParams) -> Result<Self, PluginError> {
        Ok(RandomWalk {
            params,
            rng: ChaCha8Rng::seed_from_u64(0),
        })
    }
}

impl Planner for RandomWalk {
    fn reset(&mut self, episode: &EpisodeInfo) -> Result<(), PluginError> {
        self.rng = ChaCha8Rng::seed_from_u64(episode.seed);
        Ok(())
    }

    fn plan(
        &mut self,
        _map: &MapView<'_>,
        _agent: &AgentState,
        _goal: &Goal,
    ) -> Result<Plan, PluginError> {
        let p = &self.params;
        let action = if self.rng.random::<f64>() < p.stop_probability {
            Action::Stop
        } else {
            let x = self.rng.random::<f64>() * (p.forward_weight + 2.0);
            if x < p.forward_weight {
                Action::MoveForward
            } else if x < p.forward_weight + 1.0 {
                Action::TurnLeft
            } else {
                Action::TurnRight
            }
        };
        Ok(Plan {
            action,
            status: PlanStatus::Planning,
        })
    }
}

export_plugin! {
    description: "Random baseline: uniformly random actions",
    mappers: [],
    explorations: [],
    planners: [RandomWalk],
}
