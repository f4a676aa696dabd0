//! `commonsense_mapper` — "Commonsense prior + FBE": what context alone gives,
//! with no learning. It builds the detector map exactly as `semantic_mapper` does
//! ([`nav_common::semantic::DetectorMap`]) and puts belief on the receptacles it has
//! detected, from object-on-receptacle frequencies counted in the training houses
//! (`navlab prior fit --split train --out scenes/prior.toml`; the file format and
//! the estimator `p(g on R) = (k + ½) / (n + 1)` are in [`nav_common::prior`]).
//!
//! # Fusion
//!
//! Per small goal class g of the prior, a log-odds map `L_g` ([`BeliefMap`], the
//! fusion the `contextual_mapper` uses) starts at `L_prior = logit(p0)`. When a cell
//! first becomes a cell of receptacle class R in the detector map (its semantic
//! channel R set by a frame), every g with an estimate p(g on R) gets the
//! observation `L_obs = logit p(g on R)` there, with the shared update
//! `L ← clamp(L_obs + L_old − L_prior, ±l_max)`; so a cell seen as R alone holds
//! exactly `σ(logit p0 + logit p − logit p0) = p` (within the clamp). Seeing the
//! same receptacle again in later frames applies nothing: the prior says nothing
//! new, and standing still must not saturate the belief. A cell marked as two
//! receptacle classes (a confusion of the detector) gets both observations, once
//! each. Receptacle classes without an estimate (absent from the training houses)
//! give no observation.
//!
//! # The map contract
//!
//! The contextual mapper's, so that `scripts/goal_policies/contextual.rhai` works
//! unchanged: `obstacle` and `explored` are the baseline's; the semantic map has one
//! channel per episode class, in class order; for a goal class of the prior the
//! value is `max(detected, σ(L))` — **exactly 1.0 means the detector saw the class
//! there**, beliefs stay ≤ σ(l_max) < 1, cells of no detected receptacle hold `p0`;
//! every other class is the detector's 0 / 1.
//!
//! # Parameters
//!
//! `prior` (the prior file; an absolute path as is, a relative one looked up in the
//! current directory, each of its ancestors, then the workspace the plugin was
//! built from; default `scenes/prior.toml`, the shipped fit), `p0`, `l_max`, and
//! the detector map's keys, flat. At `reset` the prior's class list must be the
//! episode's, names and order (the error names the file and the class).

use std::path::{Path, PathBuf};

use nav_common::belief::{logit, sigmoid, BeliefMap};
use nav_common::prior::CommonsensePrior;
use nav_common::semantic::{Camera, DetectorMap, DetectorParams, DETECTOR_PARAM_DOCS};
use navlab_plugin_api::abi_stable::std_types::RSlice;
use navlab_plugin_api::{
    concat_docs, export_plugin, Component, EpisodeInfo, MapView, Mapper, Observation, ParamDoc,
    Params, PluginError,
};
use serde::{Deserialize, Serialize};

/// The default prior file, relative to the repository root.
pub const DEFAULT_PRIOR: &str = "scenes/prior.toml";

/// The largest `l_max`: σ(15) is still below 1 in f32, so that 1.0 keeps meaning
/// "detected".
pub const L_MAX_LIMIT: f64 = 15.0;

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default)]
pub struct CommonsenseParams {
    /// The prior file (see the crate doc for how relative paths are found).
    pub prior: String,
    /// Probability of each goal class in a cell before any receptacle is seen.
    pub p0: f64,
    /// Log-odds clamp.
    pub l_max: f64,
    /// The shared detector map's settings, keys flat (`min_confidence = 0.8`).
    #[serde(flatten)]
    pub detector: DetectorParams,
}

impl Default for CommonsenseParams {
    fn default() -> Self {
        CommonsenseParams {
            prior: DEFAULT_PRIOR.to_string(),
            p0: 0.01,
            l_max: 4.6,
            detector: DetectorParams::default(),
        }
    }
}

const OWN_DOCS: &[ParamDoc] = &[
    (
        "prior",
        "string",
        "prior file from `navlab prior fit`; relative: from the current directory or an \
             ancestor, or the build's workspace; default scenes/prior.toml",
    ),
    (
        "p0",
        "float",
        "probability of each goal class in a cell before any receptacle is seen",
    ),
    (
        "l_max",
        "float",
        "log-odds clamp; beliefs stay at most sigmoid(l_max) < 1",
    ),
];

impl Params for CommonsenseParams {
    const DOCS: &'static [ParamDoc] = &concat_docs::<{ OWN_DOCS.len() + DETECTOR_PARAM_DOCS.len() }>(
        OWN_DOCS,
        &DETECTOR_PARAM_DOCS,
    );

    fn check(&self) -> Result<(), String> {
        self.detector.check()?;
        if self.prior.trim().is_empty() {
            return Err("prior must name a prior file (navlab prior fit --out FILE)".into());
        }
        if !(self.l_max > 0.0 && self.l_max <= L_MAX_LIMIT) {
            return Err(format!(
                "l_max must be in (0, {L_MAX_LIMIT}], got {}",
                self.l_max
            ));
        }
        if !(self.p0 > 0.0 && self.p0 < 1.0) {
            return Err(format!("p0 must be in (0, 1), got {}", self.p0));
        }
        if logit(self.p0).abs() >= self.l_max {
            return Err(format!(
                "logit(p0) = {:.3} must lie inside ±l_max = ±{}",
                logit(self.p0),
                self.l_max
            ));
        }
        Ok(())
    }
}

/// Where a `prior` path is looked for (see the crate doc), in order.
pub fn prior_candidates(prior: &str, cwd: Option<&Path>) -> Vec<PathBuf> {
    nav_common::paths::data_file_candidates(prior, cwd)
}

/// The prior file a `prior` path names: the first existing candidate.
pub fn resolve_prior(prior: &str) -> Result<PathBuf, String> {
    let cwd = std::env::current_dir().ok();
    let c = prior_candidates(prior, cwd.as_deref());
    c.iter().find(|p| p.is_file()).cloned().ok_or_else(|| {
        let tried: Vec<String> = c.iter().map(|p| p.display().to_string()).collect();
        format!(
            "prior file `{prior}` not found; looked in: {} (navlab prior fit writes one)",
            tried.join(", ")
        )
    })
}

/// Per-episode state, built at the first reset and reused.
struct Episode {
    map: DetectorMap,
    belief: BeliefMap,
    /// Episode class index of each belief channel.
    goal_class: Vec<usize>,
    /// Per episode class: the (belief channel, logit p(g on R)) it gives as a
    /// receptacle; empty for non-receptacles.
    by_receptacle: Vec<Vec<(usize, f32)>>,
    /// `classes × cells`: whether (receptacle class, cell) was already observed.
    applied: Vec<bool>,
    /// `classes × cells`: what [`Mapper::map`] shows.
    semantic: Vec<f32>,
}

pub struct CommonsenseMapper {
    params: CommonsenseParams,
    path: PathBuf,
    prior: CommonsensePrior,
    episode: Option<Episode>,
    empty: Vec<f32>,
}

impl Component for CommonsenseMapper {
    type Params = CommonsenseParams;
    const NAME: &'static str = "commonsense_mapper";
    const DESCRIPTION: &'static str =
        "Commonsense prior map: the detector map plus goal-class beliefs on detected \
         receptacles from object-on-receptacle frequencies of the training houses, fused in log-odds";
    fn new(params: CommonsenseParams) -> Result<Self, PluginError> {
        let path = resolve_prior(&params.prior).map_err(PluginError::bad_params)?;
        let text = std::fs::read_to_string(&path).map_err(|e| {
            PluginError::bad_params(format!("cannot read prior file {}: {e}", path.display()))
        })?;
        let prior = CommonsensePrior::parse(&text)
            .map_err(|e| PluginError::bad_params(format!("prior file {}: {e}", path.display())))?;
        Ok(CommonsenseMapper {
            params,
            path,
            prior,
            episode: None,
            empty: Vec::new(),
        })
    }
}

impl CommonsenseMapper {
    /// The prior file in use.
    pub fn prior_path(&self) -> &Path {
        &self.path
    }

    /// The goal classes' log-odds (`goal channels × cells`), after a reset.
    pub fn belief(&self) -> Option<&BeliefMap> {
        self.episode.as_ref().map(|e| &e.belief)
    }
}

impl Mapper for CommonsenseMapper {
    // Depth, labels and detections only: no colour image to render.
    const READS_RGB: bool = false;

    fn reset(&mut self, ep: &EpisodeInfo) -> Result<(), PluginError> {
        let classes: Vec<&str> = ep.classes.iter().map(|c| c.as_str()).collect();
        self.prior
            .check_classes(&classes)
            .map_err(|e| PluginError::failed(format!("prior file {}: {e}", self.path.display())))?;
        let index = |name: &str| classes.iter().position(|c| *c == name);
        // Belief channels: the prior's goal classes, in class order.
        let mut goal_class: Vec<usize> = self
            .prior
            .pairs
            .iter()
            .filter_map(|q| index(&q.goal))
            .collect();
        goal_class.sort_unstable();
        goal_class.dedup();
        let mut by_receptacle = vec![Vec::new(); classes.len()];
        for q in &self.prior.pairs {
            let (Some(g), Some(r)) = (index(&q.goal), index(&q.receptacle)) else {
                continue; // checked: both are classes
            };
            let ch = goal_class.binary_search(&g).expect("collected above");
            by_receptacle[r].push((ch, logit(q.p) as f32));
        }
        let cfg = self.params.detector.config(Camera::from(&ep.camera));
        let n = cfg.geom.len();
        let lp = logit(self.params.p0) as f32;
        let l_prior = vec![lp; goal_class.len()];
        let l_max = self.params.l_max as f32;
        match &mut self.episode {
            Some(e) => {
                e.map.reset(cfg, classes.len());
                if e.belief.geom == cfg.geom && e.belief.channels == goal_class.len() {
                    e.belief.l_prior = l_prior;
                    e.belief.l_max = l_max;
                    e.belief.reset();
                } else {
                    e.belief = BeliefMap::new(cfg.geom, l_prior, l_max);
                }
                e.semantic.clear();
                e.semantic.resize(classes.len() * n, 0.0);
                e.applied.clear();
                e.applied.resize(classes.len() * n, false);
                e.goal_class = goal_class;
                e.by_receptacle = by_receptacle;
            }
            None => {
                self.episode = Some(Episode {
                    map: DetectorMap::new(cfg, classes.len()),
                    belief: BeliefMap::new(cfg.geom, l_prior, l_max),
                    goal_class,
                    by_receptacle,
                    applied: vec![false; classes.len() * n],
                    semantic: vec![0.0; classes.len() * n],
                });
            }
        }
        let e = self.episode.as_mut().expect("set above");
        for &c in &e.goal_class {
            e.semantic[c * n..(c + 1) * n].fill(sigmoid(lp));
        }
        Ok(())
    }

    fn update(&mut self, obs: &Observation<'_>) -> Result<(), PluginError> {
        let Some(ep) = self.episode.as_mut() else {
            return Err(PluginError::failed("update called before reset"));
        };
        ep.map
            .check_frame(
                obs.width as usize,
                obs.height as usize,
                obs.depth.len(),
                obs.labels.len(),
            )
            .map_err(PluginError::failed)?;
        ep.map.update(
            obs.depth.as_slice(),
            obs.labels.as_slice(),
            obs.detections.iter().map(|d| (d.class, d.confidence)),
            [obs.pose.x, obs.pose.y, obs.pose.yaw],
        );
        let Episode {
            map,
            belief,
            goal_class,
            by_receptacle,
            applied,
            semantic,
        } = ep;
        let n = map.cfg.geom.len();
        let det = &map.semantic;
        // Detections first: a goal cell the detector saw is 1.0 whatever follows.
        for i in map.marked() {
            semantic[i] = 1.0;
        }
        for i in map.marked() {
            let (c, k) = (i / n, i % n);
            if by_receptacle[c].is_empty() || applied[i] {
                continue;
            }
            applied[i] = true;
            for &(ch, l_obs) in &by_receptacle[c] {
                let l = belief.observe(ch, k, l_obs);
                let gi = goal_class[ch] * n + k;
                semantic[gi] = det[gi].max(sigmoid(l));
            }
        }
        Ok(())
    }

    fn map(&self) -> MapView<'_> {
        let geom = self.params.detector.geom();
        #[allow(clippy::type_complexity)]
        let (channels, obstacle, explored, semantic, bounds): (
            usize,
            &[f32],
            &[f32],
            &[f32],
            [u32; 4],
        ) = match &self.episode {
            Some(e) => {
                // Beliefs change only on receptacle cells the detector marked, but
                // the union keeps the rule true whatever the fusion touches.
                let mut w = e.map.written();
                w.union(&e.belief.written);
                (
                    e.map.channels,
                    &e.map.geo.obstacle,
                    &e.map.geo.explored,
                    &e.semantic,
                    w.bounds(),
                )
            }
            None => (0, &self.empty, &self.empty, &self.empty, [0; 4]),
        };
        MapView {
            width: geom.width as u32,
            height: geom.height as u32,
            channels: channels as u32,
            resolution: geom.res,
            origin: geom.origin,
            obstacle: RSlice::from_slice(obstacle),
            explored: RSlice::from_slice(explored),
            semantic: RSlice::from_slice(semantic),
            bounds,
        }
    }
}

export_plugin! {
    description: "Commonsense prior mapper: beliefs on detected receptacles from training-house object-on-receptacle frequencies",
    mappers: [CommonsenseMapper],
    explorations: [],
    planners: [],
}
