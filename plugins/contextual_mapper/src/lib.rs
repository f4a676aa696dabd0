//! `contextual_mapper` — the contextual probabilistic mapper of "Small Object
//! Navigation with Context Information": a network predicts, from the current RGB-D
//! frame and a crop of the agent's own detector map (the *context*), where the goal
//! classes are around the agent, and the predictions are fused over time into a
//! global belief map. The network is an ONNX model run by ONNX Runtime
//! ([`ort_runtime`]), described by a model card ([`card`]).
//!
//! Per frame:
//!
//! 1. The detector map is updated exactly as `semantic_mapper` does it
//!    ([`nav_common::semantic::DetectorMap`]): obstacle, explored and one binary
//!    channel per class.
//! 2. Every `predict_every` frames (the first frame included) the network runs on
//!    `rgb / 255`, the depth as observed, and the context: the centred,
//!    heading-up crop of the detector map ([`nav_common::egocentric::crop_centred`],
//!    the function the training data is cropped with), or zeros when the card says
//!    `context_input = "zeros"`.
//! 3. Its logits are fused into the global log-odds `L` of each output class
//!    ([`fusion`]): `L ← clamp(L_obs + L_old − L_prior, −l_max, l_max)`,
//!    `L_prior = logit(prior)`.
//!
//! # The map contract (what goal policies may rely on)
//!
//! `obstacle` and `explored` are the baseline's. The semantic map has one channel
//! per episode class, in class order:
//!
//! * for a class the model predicts (the card's `output_classes`: the goal
//!   classes), the value is `max(detected, σ(L))`: **exactly 1.0 means the detector
//!   saw the class there**; any value below 1 is a belief, and beliefs never exceed
//!   `σ(l_max)` < 1 (0.99 at the default `l_max` = 4.6); cells never predicted hold
//!   `prior`;
//! * for every other class, the detector's 0 / 1, as `semantic_mapper`.
//!
//! # Finding the model
//!
//! `model` is the path of a model card. An absolute path is used as is. A relative
//! one is looked up, first match wins, in: the current directory, each of its
//! ancestors, and the workspace the plugin was built from. The default is
//! `$NAVLAB_CONTEXTUAL_MODEL` if set, else
//! `plugins/contextual_mapper/model/contextual.toml` (found from the repository root
//! or any folder below it). The card is loaded, ONNX Runtime opens the model, and the
//! session's tensors are checked against the card when the mapper is built; the
//! card's classes are checked against each episode's at `reset`.

pub mod card;
pub mod fusion;
pub mod ort_runtime;

use std::path::{Path, PathBuf};

use nav_common::semantic::{Camera, DetectorMap, DetectorParams, DETECTOR_PARAM_DOCS};
use navlab_plugin_api::abi_stable::std_types::RSlice;
use navlab_plugin_api::{
    concat_docs, export_plugin, Component, EpisodeInfo, MapView, Mapper, Observation, ParamDoc,
    Params, PluginError,
};
use ort::session::Session;
use ort::value::TensorRef;
use serde::{Deserialize, Serialize};

use crate::card::{ContextInput, Dims, ModelCard};
use crate::fusion::{logit, sigmoid, BeliefMap};
use nav_common::projection::CellWindow;

/// The default model card, relative to the repository root.
pub const DEFAULT_MODEL: &str = "plugins/contextual_mapper/model/contextual.toml";
/// Overrides [`DEFAULT_MODEL`] as the default of `model`.
pub const MODEL_ENV_VAR: &str = "NAVLAB_CONTEXTUAL_MODEL";

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default)]
pub struct ContextualParams {
    /// The model card (see the crate doc for how relative paths are found).
    pub model: String,
    /// ONNX Runtime intra-op threads.
    pub threads: u32,
    /// Frames between network runs (1: every frame).
    pub predict_every: u32,
    /// Log-odds clamp.
    pub l_max: f64,
    /// Prior probability p0 of every output class in every cell; 0 (the default)
    /// takes the card's per-class `map.prior`, or 0.01 if the card has none.
    pub prior: f64,
    /// The shared detector map's settings, keys flat (`min_confidence = 0.8`).
    #[serde(flatten)]
    pub detector: DetectorParams,
}

impl Default for ContextualParams {
    fn default() -> Self {
        ContextualParams {
            model: std::env::var(MODEL_ENV_VAR)
                .ok()
                .filter(|v| !v.is_empty())
                .unwrap_or_else(|| DEFAULT_MODEL.to_string()),
            threads: 1,
            predict_every: 1,
            l_max: 4.6,
            prior: 0.0,
            detector: DetectorParams::default(),
        }
    }
}

/// The largest `l_max`: σ(15) is still below 1 in f32, so that 1.0 keeps meaning
/// "detected".
pub const L_MAX_LIMIT: f64 = 15.0;

/// p0 when neither the `prior` parameter nor the card's `map.prior` gives one.
pub const FALLBACK_PRIOR: f64 = 0.01;

/// The contextual mapper's own parameters; the detector map's follow.
const OWN_DOCS: &[ParamDoc] = &[
    (
        "model",
        "string",
        "model card (.toml); relative: from the current directory or an ancestor, or the \
             build's workspace; default $NAVLAB_CONTEXTUAL_MODEL, else the shipped model",
    ),
    ("threads", "integer", "ONNX Runtime intra-op threads"),
    (
        "predict_every",
        "integer",
        "frames between network runs (1: every frame)",
    ),
    (
        "l_max",
        "float",
        "log-odds clamp; beliefs stay at most sigmoid(l_max) < 1",
    ),
    (
        "prior",
        "float",
        "prior probability of each predicted class in a cell; 0 = the card's map.prior (else 0.01)",
    ),
];

impl Params for ContextualParams {
    const DOCS: &'static [ParamDoc] = &concat_docs::<{ OWN_DOCS.len() + DETECTOR_PARAM_DOCS.len() }>(
        OWN_DOCS,
        &DETECTOR_PARAM_DOCS,
    );

    fn check(&self) -> Result<(), String> {
        self.detector.check()?;
        if !(1..=64).contains(&self.threads) {
            return Err(format!("threads must be in 1..=64, got {}", self.threads));
        }
        if self.predict_every == 0 {
            return Err("predict_every must be at least 1".into());
        }
        if !(self.l_max > 0.0 && self.l_max <= L_MAX_LIMIT) {
            return Err(format!(
                "l_max must be in (0, {L_MAX_LIMIT}], got {}",
                self.l_max
            ));
        }
        if self.prior != 0.0 && !(self.prior > 0.0 && self.prior < 1.0) {
            return Err(format!(
                "prior must be in (0, 1) (or 0: the card's), got {}",
                self.prior
            ));
        }
        if self.prior != 0.0 && logit(self.prior).abs() >= self.l_max {
            return Err(format!(
                "logit(prior) = {:.3} must lie inside ±l_max = ±{}",
                logit(self.prior),
                self.l_max
            ));
        }
        if self.model.trim().is_empty() {
            return Err("model must name a model card".into());
        }
        Ok(())
    }
}

/// Where a `model` path is looked for (see the crate doc), in order.
pub fn model_candidates(model: &str, cwd: Option<&Path>) -> Vec<PathBuf> {
    nav_common::paths::data_file_candidates(model, cwd)
}

/// The model card a `model` path names: the first existing candidate.
pub fn resolve_model(model: &str) -> Result<PathBuf, String> {
    let cwd = std::env::current_dir().ok();
    let c = model_candidates(model, cwd.as_deref());
    c.iter().find(|p| p.is_file()).cloned().ok_or_else(|| {
        let tried: Vec<String> = c.iter().map(|p| p.display().to_string()).collect();
        format!(
            "model card `{model}` not found; looked in: {} (set `model`, or {MODEL_ENV_VAR})",
            tried.join(", ")
        )
    })
}

/// A card and the ONNX Runtime session of its model, checked against each other.
pub struct Model {
    pub card: ModelCard,
    pub dims: Dims,
    pub session: Session,
}

impl Model {
    /// Loads the card at `path`, opens its model with `threads` intra-op threads
    /// and checks the session's tensors against the card.
    pub fn open(path: &Path, threads: usize) -> Result<Model, String> {
        let card = ModelCard::load(path)?;
        let dims = card.dims()?;
        let session = ort_runtime::session(&card.onnx_path, threads)?;
        card.check_session(&session)?;
        Ok(Model {
            card,
            dims,
            session,
        })
    }
}

impl Episode {
    /// The window outside which obstacle and explored are 0 and every semantic
    /// channel holds its background ([`Episode::background`]): the detector map's
    /// written window plus every fused prediction square.
    fn written(&self) -> CellWindow {
        let mut w = self.map.written();
        w.union(&self.belief.written);
        w
    }

    /// What semantic channel `ch` holds outside [`Episode::written`]: σ(prior) for
    /// a goal class the network predicts, else 0.
    fn background(&self, ch: usize) -> f32 {
        match self.out_class.iter().position(|&c| c == ch) {
            Some(o) => sigmoid(self.belief.l_prior[o]),
            None => 0.0,
        }
    }
}

/// Per-episode state, built at the first reset and reused.
struct Episode {
    map: DetectorMap,
    belief: BeliefMap,
    /// Episode class index of each output channel.
    out_class: Vec<usize>,
    /// `classes × cells`: what [`Mapper::map`] shows.
    semantic: Vec<f32>,
    frame: u64,
}

pub struct ContextualMapper {
    params: ContextualParams,
    model: Model,
    /// Network inputs and output, reused every run.
    rgb: Vec<f32>,
    depth: Vec<f32>,
    context: Vec<f32>,
    logits: Vec<f32>,
    episode: Option<Episode>,
    empty: Vec<f32>,
}

impl Component for ContextualMapper {
    type Params = ContextualParams;
    const NAME: &'static str = "contextual_mapper";
    const DESCRIPTION: &'static str =
        "Contextual probabilistic map: the detector map plus goal-class beliefs \
         from an ONNX network fed RGB-D and a crop of the detector map, fused in log-odds";
    fn new(params: ContextualParams) -> Result<Self, PluginError> {
        let path = resolve_model(&params.model).map_err(PluginError::bad_params)?;
        let model = Model::open(&path, params.threads as usize).map_err(PluginError::failed)?;
        let c = &model.card.map;
        for (what, r) in [("map_res", c.map_res), ("context_res", c.context_res)] {
            if (r - params.detector.resolution).abs() > 1e-9 {
                return Err(PluginError::bad_params(format!(
                    "resolution is {} m but the model card {} has {what} = {r} m; they must be equal",
                    params.detector.resolution,
                    path.display()
                )));
            }
        }
        let d = model.dims;
        Ok(ContextualMapper {
            rgb: vec![0.0; 3 * d.height * d.width],
            depth: vec![0.0; d.height * d.width],
            context: vec![0.0; d.context_channels * d.context_size * d.context_size],
            logits: vec![0.0; d.out_channels * d.out_size * d.out_size],
            params,
            model,
            episode: None,
            empty: Vec::new(),
        })
    }
}

impl ContextualMapper {
    /// The loaded model (card, shapes, session).
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The output classes' log-odds (`output channels × cells`), after a reset.
    pub fn belief(&self) -> Option<&BeliefMap> {
        self.episode.as_ref().map(|e| &e.belief)
    }

    /// Runs the network on the current frame and the episode's map, leaving the
    /// logits in `self.logits`.
    fn predict(&mut self, obs: &Observation<'_>, pose: [f64; 3]) -> Result<(), PluginError> {
        let Some(ep) = self.episode.as_ref() else {
            return Err(PluginError::failed("update called before reset"));
        };
        let d = self.model.dims;
        let (h, w) = (d.height, d.width);
        let rgb = obs.rgb.as_slice();
        if rgb.len() != h * w * 3 {
            return Err(PluginError::failed(format!(
                "observation has {} rgb values; expected {h}×{w}×3",
                rgb.len()
            )));
        }
        let plane = h * w;
        for (p, px) in rgb.chunks_exact(3).enumerate() {
            for (ch, &v) in px.iter().enumerate() {
                self.rgb[ch * plane + p] = v as f32 / 255.0;
            }
        }
        self.depth.copy_from_slice(obs.depth.as_slice());
        match self.model.card.context_input {
            ContextInput::Zeros => self.context.fill(0.0),
            ContextInput::Map => ep.map.crop_centred(
                pose,
                d.context_size,
                self.model.card.map.context_res,
                &mut self.context,
            ),
        }
        let card = &self.model.card;
        let run_err = |e: ort::Error| {
            PluginError::failed(format!(
                "ONNX Runtime failed running {}: {e}",
                card.onnx_path.display()
            ))
        };
        let rgb_t =
            TensorRef::from_array_view(([1usize, 3, h, w], &self.rgb[..])).map_err(run_err)?;
        let depth_t =
            TensorRef::from_array_view(([1usize, 1, h, w], &self.depth[..])).map_err(run_err)?;
        let s = d.context_size;
        let ctx_t =
            TensorRef::from_array_view(([1usize, d.context_channels, s, s], &self.context[..]))
                .map_err(run_err)?;
        let outputs = self
            .model
            .session
            .run(ort::inputs![
                card.inputs.rgb.name.as_str() => rgb_t,
                card.inputs.depth.name.as_str() => depth_t,
                card.inputs.context.name.as_str() => ctx_t,
            ])
            .map_err(run_err)?;
        let name = card.outputs.logits.name.as_str();
        let Some(out) = outputs.get(name) else {
            return Err(PluginError::failed(format!(
                "{}: the model gave no `{name}` output",
                card.onnx_path.display()
            )));
        };
        let (shape, values) = out.try_extract_tensor::<f32>().map_err(run_err)?;
        if values.len() != self.logits.len() {
            return Err(PluginError::failed(format!(
                "{}: `{name}` has shape {:?}; the card says {:?}",
                card.onnx_path.display(),
                &shape[..],
                card.outputs.logits.shape
            )));
        }
        if let Some(i) = values.iter().position(|v| !v.is_finite()) {
            return Err(PluginError::failed(format!(
                "{}: `{name}`[{i}] is {}; logits must be finite",
                card.onnx_path.display(),
                values[i]
            )));
        }
        self.logits.copy_from_slice(values);
        Ok(())
    }
}

impl Mapper for ContextualMapper {
    fn reset(&mut self, ep: &EpisodeInfo) -> Result<(), PluginError> {
        let card = &self.model.card;
        let classes: Vec<&str> = ep.classes.iter().map(|c| c.as_str()).collect();
        card.check_classes(&classes, ep.class_groups.as_slice())
            .map_err(PluginError::failed)?;
        let d = self.model.dims;
        if (ep.camera.width as usize, ep.camera.height as usize) != (d.width, d.height) {
            return Err(PluginError::failed(format!(
                "the camera is {}×{} but the model {} takes {}×{} images",
                ep.camera.width,
                ep.camera.height,
                card.path.display(),
                d.width,
                d.height
            )));
        }
        let cfg = self.params.detector.config(Camera::from(&ep.camera));
        let out_class: Vec<usize> = card
            .map
            .output_classes
            .iter()
            .map(|n| classes.iter().position(|c| c == n).unwrap_or(usize::MAX))
            .collect();
        let n = cfg.geom.len();
        let l_prior: Vec<f32> = match (&card.map.prior, self.params.prior) {
            (_, p) if p > 0.0 => vec![logit(p) as f32; out_class.len()],
            (Some(ps), _) => ps.iter().map(|&p| logit(p) as f32).collect(),
            (None, _) => vec![logit(FALLBACK_PRIOR) as f32; out_class.len()],
        };
        let l_max = self.params.l_max as f32;
        // Reused buffers are cleared through the window the last episode wrote
        // (a full pass over a 1632² map of 26 channels is ~280 MB of writes).
        let reuse = self.episode.as_ref().is_some_and(|e| {
            e.map.cfg.geom == cfg.geom
                && e.map.channels == classes.len()
                && e.belief.channels == out_class.len()
                && e.belief.l_prior == l_prior
                && e.out_class == out_class
        });
        match &mut self.episode {
            Some(e) if reuse => {
                let w = e.written();
                let width = cfg.geom.width;
                for ch in 0..classes.len() {
                    let bg = e.background(ch);
                    w.fill(&mut e.semantic[ch * n..(ch + 1) * n], width, bg);
                }
                e.map.reset(cfg, classes.len());
                e.belief.l_max = l_max;
                e.belief.reset_written();
                e.frame = 0;
            }
            _ => {
                let mut e = Episode {
                    map: DetectorMap::new(cfg, classes.len()),
                    belief: BeliefMap::new(cfg.geom, l_prior.clone(), l_max),
                    semantic: vec![0.0; classes.len() * n],
                    out_class,
                    frame: 0,
                };
                // Cells never predicted show the prior.
                for (&c, &lp) in e.out_class.iter().zip(&l_prior) {
                    if c < classes.len() {
                        e.semantic[c * n..(c + 1) * n].fill(sigmoid(lp));
                    }
                }
                self.episode = Some(e);
            }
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
        for k in ep.map.marked() {
            ep.semantic[k] = 1.0;
        }
        let predict = ep.frame % self.params.predict_every as u64 == 0;
        ep.frame += 1;
        if predict {
            let pose = [obs.pose.x as f64, obs.pose.y as f64, obs.pose.yaw as f64];
            self.predict(obs, pose)?;
            let d = self.model.dims;
            let res = self.model.card.map.map_res;
            let ep = self.episode.as_mut().expect("checked above");
            let n = ep.map.cfg.geom.len();
            let Episode {
                map,
                belief,
                out_class,
                semantic,
                ..
            } = ep;
            let det = &map.semantic;
            belief.fuse(&self.logits, d.out_size, res, pose, |k, o, l| {
                let i = out_class[o] * n + k;
                semantic[i] = det[i].max(sigmoid(l));
            });
        }
        Ok(())
    }

    fn map(&self) -> MapView<'_> {
        let geom = self.params.detector.geom();
        let (channels, obstacle, explored, semantic, bounds): (
            usize,
            &[f32],
            &[f32],
            &[f32],
            [u32; 4],
        ) = match &self.episode {
            Some(e) => (
                e.map.channels,
                &e.map.geo.obstacle,
                &e.map.geo.explored,
                &e.semantic,
                e.written().bounds(),
            ),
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
    description: "Contextual probabilistic mapper (Small Object Navigation with Context Information), ONNX Runtime",
    mappers: [ContextualMapper],
    explorations: [],
    planners: [],
}
