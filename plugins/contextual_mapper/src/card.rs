//! The model card: the TOML file next to an ONNX model that says what the model
//! takes and gives (format 1, specified in `plugins/contextual_mapper/CARD.md`),
//! and the checks that the model, the card and the episode agree.
//!
//! * [`ModelCard::load`] parses a card (unknown fields are errors, except in the
//!   free-form `[training]` table), resolves `onnx` against the card's folder,
//!   checks that the file exists and that the card agrees with itself (tensor
//!   ranks, channel counts = class counts, square maps).
//! * [`ModelCard::check_session`] compares an ONNX Runtime session's inputs and
//!   outputs with the card (names, float32, shapes; a dynamic model dimension
//!   accepts the card's).
//! * [`ModelCard::check_classes`] compares the card's class lists with an episode's.
//!
//! Every error names the card (or the ONNX file) and what differs.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use ort::session::Session;
use ort::value::{TensorElementType, ValueType};
use serde::{Deserialize, Serialize};

/// The card format this crate reads.
pub const FORMAT: u32 = 1;

/// Most elements one tensor of a card may have (1 GiB of float32).
pub const MAX_TENSOR_ELEMENTS: i64 = 1 << 28;

/// What feeds the `context` input.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ContextInput {
    /// The crop of the agent's own detector map.
    Map,
    /// Zeros (the no-context ablation).
    Zeros,
}

/// One tensor: its name in the ONNX graph and its shape.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TensorSpec {
    pub name: String,
    pub shape: Vec<i64>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Inputs {
    pub rgb: TensorSpec,
    pub depth: TensorSpec,
    pub context: TensorSpec,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Outputs {
    pub logits: TensorSpec,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MapSpec {
    /// Context channel order.
    pub input_classes: Vec<String>,
    /// Logit channel order.
    pub output_classes: Vec<String>,
    /// Metres per context cell.
    pub context_res: f64,
    /// Metres per output cell.
    pub map_res: f64,
    /// The model's own base rate per output class: the mean predicted probability
    /// over the cells of held-out samples, written by the trainer. It is the
    /// `L_prior` of the fusion — what the model says when the input is no evidence
    /// either way — so a prediction only moves the belief where it departs from the
    /// model's average. (A loss that weights positives up makes this far higher than
    /// the true base rate.) Optional; without it the mapper's `prior` applies.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub prior: Option<Vec<f64>>,
}

/// A parsed, self-consistent model card.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelCard {
    pub format: u32,
    pub name: String,
    /// The ONNX file, relative to the card (as written).
    pub onnx: String,
    #[serde(default)]
    pub description: String,
    #[serde(default)]
    pub pretrained: bool,
    pub context_input: ContextInput,
    pub inputs: Inputs,
    pub outputs: Outputs,
    pub map: MapSpec,
    /// Written by the trainer; free-form, not read by the plugin.
    #[serde(default)]
    pub training: toml::Table,
    /// Where the card was read from.
    #[serde(skip)]
    pub path: PathBuf,
    /// `onnx` resolved against the card's folder.
    #[serde(skip)]
    pub onnx_path: PathBuf,
}

/// The shapes the plugin runs with, read off a checked card.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Dims {
    /// Camera image, pixels.
    pub height: usize,
    pub width: usize,
    /// Context channels and side.
    pub context_channels: usize,
    pub context_size: usize,
    /// Output channels and side.
    pub out_channels: usize,
    pub out_size: usize,
}

impl ModelCard {
    /// Reads and checks the card at `path` (see the module doc).
    pub fn load(path: &Path) -> Result<ModelCard, String> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("cannot read the model card {}: {e}", path.display()))?;
        let mut card = ModelCard::parse(&text).map_err(|e| format!("{}: {e}", path.display()))?;
        card.path = path.to_path_buf();
        let dir = path.parent().unwrap_or(Path::new(""));
        card.onnx_path = dir.join(&card.onnx);
        if !card.onnx_path.is_file() {
            return Err(format!(
                "{}: the ONNX file {} (onnx = \"{}\") does not exist",
                path.display(),
                card.onnx_path.display(),
                card.onnx
            ));
        }
        Ok(card)
    }

    /// Parses card text and checks it agrees with itself; `path` and `onnx_path`
    /// are left empty. Errors name the field.
    pub fn parse(text: &str) -> Result<ModelCard, String> {
        let card: ModelCard = toml::from_str(text).map_err(|e| describe(text, &e))?;
        card.dims()?;
        Ok(card)
    }

    /// The run-time shapes, checking the card's internal consistency.
    pub fn dims(&self) -> Result<Dims, String> {
        if self.format != FORMAT {
            return Err(format!(
                "`format` is {}; this plugin reads format {FORMAT}",
                self.format
            ));
        }
        let shape = |what: &str, t: &TensorSpec, ch: Option<usize>| -> Result<[usize; 3], String> {
            let s = &t.shape;
            if s.len() != 4 || s[0] != 1 || s[1..].iter().any(|&d| d <= 0) {
                return Err(format!(
                    "`{what}.shape` is {s:?}; it must be [1, channels, height, width] with positive sizes"
                ));
            }
            // A dynamic dimension of the model accepts any size the card gives, and
            // the plugin allocates its buffers from these: a size whose buffer could
            // not be allocated (or whose element count overflows) is the card's error.
            let elements = s[1..]
                .iter()
                .try_fold(1i64, |n, &d| n.checked_mul(d))
                .filter(|&n| n <= MAX_TENSOR_ELEMENTS);
            if elements.is_none() {
                return Err(format!(
                    "`{what}.shape` is {s:?}: more than {MAX_TENSOR_ELEMENTS} elements"
                ));
            }
            let d = [s[1] as usize, s[2] as usize, s[3] as usize];
            if let Some(c) = ch {
                if d[0] != c {
                    return Err(format!(
                        "`{what}.shape` has {} channels; expected {c}",
                        d[0]
                    ));
                }
            }
            Ok(d)
        };
        let rgb = shape("inputs.rgb", &self.inputs.rgb, Some(3))?;
        let depth = shape("inputs.depth", &self.inputs.depth, Some(1))?;
        if rgb[1..] != depth[1..] {
            return Err(format!(
                "`inputs.rgb.shape` {:?} and `inputs.depth.shape` {:?} disagree on the image size",
                self.inputs.rgb.shape, self.inputs.depth.shape
            ));
        }
        let ctx = shape(
            "inputs.context",
            &self.inputs.context,
            Some(self.map.input_classes.len()),
        )
        .map_err(|e| format!("{e} (one per `map.input_classes`)"))?;
        let out = shape(
            "outputs.logits",
            &self.outputs.logits,
            Some(self.map.output_classes.len()),
        )
        .map_err(|e| format!("{e} (one per `map.output_classes`)"))?;
        for (what, t, d) in [
            ("inputs.context", &self.inputs.context, ctx),
            ("outputs.logits", &self.outputs.logits, out),
        ] {
            if d[1] != d[2] {
                return Err(format!(
                    "`{what}.shape` is {:?}; the map must be square (height = width)",
                    t.shape
                ));
            }
        }
        if let Some(p) = &self.map.prior {
            if p.len() != self.map.output_classes.len() {
                return Err(format!(
                    "`map.prior` has {} values but `map.output_classes` has {} classes",
                    p.len(),
                    self.map.output_classes.len()
                ));
            }
            if let Some((i, v)) = p
                .iter()
                .enumerate()
                .find(|(_, v)| !(**v > 0.0 && **v < 1.0))
            {
                return Err(format!(
                    "`map.prior` value {v} (class `{}`) must be a probability in (0, 1)",
                    self.map.output_classes[i]
                ));
            }
        }
        for (what, r) in [
            ("map.context_res", self.map.context_res),
            ("map.map_res", self.map.map_res),
        ] {
            if !(r.is_finite() && r > 0.0) {
                return Err(format!(
                    "`{what}` is {r}; it must be a positive number of metres"
                ));
            }
        }
        let names = [
            &self.inputs.rgb.name,
            &self.inputs.depth.name,
            &self.inputs.context.name,
        ];
        if names.iter().collect::<BTreeSet<_>>().len() != 3 {
            return Err(format!(
                "`inputs.rgb.name`, `inputs.depth.name` and `inputs.context.name` must differ: {names:?}"
            ));
        }
        Ok(Dims {
            height: rgb[1],
            width: rgb[2],
            context_channels: ctx[0],
            context_size: ctx[1],
            out_channels: out[0],
            out_size: out[1],
        })
    }

    /// Whether an ONNX Runtime session of the card's model has exactly the card's
    /// inputs and outputs: names, float32 element type, shapes (a dynamic model
    /// dimension accepts the card's size).
    pub fn check_session(&self, session: &Session) -> Result<(), String> {
        let file = self.onnx_path.display();
        let model: Vec<(String, Option<Vec<i64>>, bool)> = session
            .inputs()
            .iter()
            .chain(session.outputs())
            .map(|o| {
                let (shape, f32) = match o.dtype() {
                    ValueType::Tensor { ty, shape, .. } => {
                        (Some(shape.to_vec()), *ty == TensorElementType::Float32)
                    }
                    _ => (None, false),
                };
                (o.name().to_string(), shape, f32)
            })
            .collect();
        let n_in = session.inputs().len();
        let names = |r: std::ops::Range<usize>| -> Vec<&str> {
            model[r].iter().map(|m| m.0.as_str()).collect()
        };
        let want_in: BTreeSet<&str> = [
            &self.inputs.rgb.name,
            &self.inputs.depth.name,
            &self.inputs.context.name,
        ]
        .into_iter()
        .map(String::as_str)
        .collect();
        let have_in: BTreeSet<&str> = names(0..n_in).into_iter().collect();
        if want_in != have_in {
            return Err(format!(
                "{file}: the model's inputs are {:?}; the card {} declares {:?}",
                names(0..n_in),
                self.path.display(),
                want_in
            ));
        }
        let have_out = names(n_in..model.len());
        if have_out != [self.outputs.logits.name.as_str()] {
            return Err(format!(
                "{file}: the model's outputs are {have_out:?}; the card {} declares [{:?}]",
                self.path.display(),
                self.outputs.logits.name
            ));
        }
        let specs = [
            ("inputs.rgb", &self.inputs.rgb),
            ("inputs.depth", &self.inputs.depth),
            ("inputs.context", &self.inputs.context),
            ("outputs.logits", &self.outputs.logits),
        ];
        for (what, spec) in specs {
            let Some((name, shape, f32)) = model.iter().find(|m| m.0 == spec.name) else {
                continue;
            };
            let Some(shape) = shape else {
                return Err(format!("{file}: `{name}` is not a tensor"));
            };
            if !f32 {
                return Err(format!("{file}: tensor `{name}` is not float32"));
            }
            let agrees = shape.len() == spec.shape.len()
                && shape
                    .iter()
                    .zip(&spec.shape)
                    .all(|(&m, &c)| m < 0 || m == c);
            if !agrees {
                return Err(format!(
                    "{file}: tensor `{name}` has shape {shape:?} in the model but {:?} in the card \
                     ({what}.shape of {})",
                    spec.shape,
                    self.path.display()
                ));
            }
        }
        Ok(())
    }

    /// Whether the card's classes are the episode's: `input_classes` = all classes
    /// in order, `output_classes` = the goal classes (group 0 big, then group 1
    /// small, each in class order). The error names the first difference.
    pub fn check_classes<S: AsRef<str>>(&self, classes: &[S], groups: &[u8]) -> Result<(), String> {
        let all: Vec<&str> = classes.iter().map(|c| c.as_ref()).collect();
        let mut goals: Vec<&str> = Vec::new();
        for g in [0u8, 1] {
            goals.extend(
                all.iter()
                    .zip(groups)
                    .filter(|(_, &cg)| cg == g)
                    .map(|(c, _)| *c),
            );
        }
        let card = self.path.display();
        first_difference(&self.map.input_classes, &all).map_or(Ok(()), |d| {
            Err(format!(
                "{card}: `map.input_classes` differs from the episode's classes: {d}"
            ))
        })?;
        first_difference(&self.map.output_classes, &goals).map_or(Ok(()), |d| {
            Err(format!(
                "{card}: `map.output_classes` differs from the episode's goal classes (big, then small): {d}"
            ))
        })
    }
}

/// The first position where `card` and `episode` differ, described.
fn first_difference(card: &[String], episode: &[&str]) -> Option<String> {
    let n = card.len().max(episode.len());
    (0..n).find_map(|i| match (card.get(i), episode.get(i)) {
        (Some(a), Some(b)) if a == b => None,
        (Some(a), Some(b)) => Some(format!(
            "entry {i} is `{a}` in the card but `{b}` in the episode"
        )),
        (Some(a), None) => Some(format!(
            "the card has {} entries, the episode {}; the first extra is `{a}`",
            card.len(),
            episode.len()
        )),
        (None, Some(b)) => Some(format!(
            "the card has {} entries, the episode {}; the first missing is `{b}`",
            card.len(),
            episode.len()
        )),
        (None, None) => None,
    })
}

/// A one-line account of a TOML error with the line it points at (which holds the
/// field, when the error is in a value).
fn describe(text: &str, e: &toml::de::Error) -> String {
    let msg = match e.message().trim() {
        "" => "invalid TOML syntax",
        m => m,
    };
    let Some(span) = e.span() else {
        return msg.to_string();
    };
    let start = span.start.min(text.len());
    if !text.is_char_boundary(start) {
        return msg.to_string();
    }
    let line_start = text[..start].rfind('\n').map_or(0, |i| i + 1);
    let line_no = text[..line_start].matches('\n').count() + 1;
    let line = text[line_start..].lines().next().unwrap_or("").trim();
    format!("{msg} (line {line_no}: `{line}`)")
}
