//! The model card (`NAME.toml` next to `NAME.onnx`), format 1 of
//! `plugins/contextual_mapper/CARD.md`. Only the contract's keys are written; everything else
//! worth knowing goes into TOML comments.

use std::fmt::Write;

use crate::data::Classes;
use crate::model::{CTX, OUT, RGB_H, RGB_W};

/// What the `[training]` section records.
#[derive(Debug, Clone)]
pub struct TrainingInfo {
    pub command: String,
    pub seed: u64,
    pub loss: String,
    pub beta: f64,
    pub sampling: String,
    pub samples: usize,
    /// Priority-sampling rounds trained.
    pub rounds: usize,
    /// Passes over the cached pool: rounds × draws per round / pool size.
    pub epochs: f64,
    pub houses: Vec<String>,
    pub held_out_house: String,
    pub wall_time_s: f64,
    pub samples_per_s: f64,
    pub parameters: usize,
    pub loss_curve: String,
    pub held_out_bce: f64,
    /// `(class, AP)`; `None` when the held-out samples have no positive cell.
    pub per_class_ap: Vec<(String, Option<f64>)>,
    /// Free-form lines written as comments in `[training]`.
    pub notes: Vec<String>,
}

#[derive(Debug, Clone)]
pub struct Card {
    pub name: String,
    pub onnx: String,
    pub description: String,
    pub context_input: String,
    pub classes: Classes,
    pub context_res: f64,
    pub map_res: f64,
    /// The model's mean predicted probability per output class on the held-out
    /// samples (`map.prior`, the fusion's L_prior).
    pub prior: Option<Vec<f64>>,
    pub training: TrainingInfo,
}

/// The `prior = [...]` line of `[map]`.
pub fn prior_line(prior: &[f64]) -> String {
    let v: Vec<String> = prior
        .iter()
        .map(|&p| format!("{:.6e}", p.clamp(1e-9, 1.0 - 1e-9)))
        .collect();
    format!("prior = [{}]", v.join(", "))
}

/// `text` (a card) with its `[map]` `prior` line set to `prior` (replaced in
/// place, or added after the section's last line).
pub fn with_prior(text: &str, prior: &[f64]) -> String {
    let line = prior_line(prior);
    let mut lines: Vec<String> = Vec::new();
    let mut section = String::new();
    let mut map_end = None;
    let mut replaced = false;
    for l in text.lines() {
        let t = l.trim();
        if t.starts_with('[') {
            section = t.to_string();
        }
        let is_prior = t
            .strip_prefix("prior")
            .is_some_and(|r| r.trim_start().starts_with('='));
        if section == "[map]" && is_prior {
            lines.push(line.clone());
            replaced = true;
            continue;
        }
        lines.push(l.to_string());
        if section == "[map]" && !t.is_empty() {
            map_end = Some(lines.len());
        }
    }
    if !replaced {
        match map_end {
            Some(k) => lines.insert(k, line),
            None => {
                lines.push(String::new());
                lines.push("[map]".into());
                lines.push(line);
            }
        }
    }
    let mut s = lines.join("\n");
    s.push('\n');
    s
}

fn q(s: &str) -> String {
    toml::Value::String(s.to_string()).to_string()
}

fn list(v: &[String]) -> String {
    let items: Vec<String> = v.iter().map(|s| q(s)).collect();
    format!("[{}]", items.join(", "))
}

fn key(s: &str) -> String {
    if !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
    {
        s.to_string()
    } else {
        q(s)
    }
}

fn float(v: f64) -> String {
    if v.is_finite() {
        let s = format!("{v}");
        if s.contains('.') || s.contains('e') {
            s
        } else {
            format!("{s}.0")
        }
    } else {
        "nan".into()
    }
}

impl Card {
    pub fn to_toml(&self) -> String {
        let t = &self.training;
        let mut s = String::new();
        let c_in = self.classes.c_in();
        let c_out = self.classes.c_out();
        writeln!(s, "format = 1").unwrap();
        writeln!(s, "name = {}", q(&self.name)).unwrap();
        writeln!(s, "onnx = {}", q(&self.onnx)).unwrap();
        writeln!(s, "description = {}", q(&self.description)).unwrap();
        writeln!(s, "pretrained = false").unwrap();
        writeln!(s, "context_input = {}", q(&self.context_input)).unwrap();
        writeln!(s).unwrap();
        writeln!(s, "[inputs]").unwrap();
        writeln!(
            s,
            "rgb = {{ name = \"rgb\", shape = [1, 3, {RGB_H}, {RGB_W}] }}"
        )
        .unwrap();
        writeln!(
            s,
            "depth = {{ name = \"depth\", shape = [1, 1, {RGB_H}, {RGB_W}] }}"
        )
        .unwrap();
        writeln!(
            s,
            "context = {{ name = \"context\", shape = [1, {c_in}, {CTX}, {CTX}] }}"
        )
        .unwrap();
        writeln!(s).unwrap();
        writeln!(s, "[outputs]").unwrap();
        writeln!(
            s,
            "logits = {{ name = \"logits\", shape = [1, {c_out}, {OUT}, {OUT}] }}"
        )
        .unwrap();
        writeln!(s).unwrap();
        writeln!(s, "[map]").unwrap();
        writeln!(s, "input_classes = {}", list(&self.classes.input)).unwrap();
        writeln!(s, "output_classes = {}", list(&self.classes.output)).unwrap();
        writeln!(s, "context_res = {}", float(self.context_res)).unwrap();
        writeln!(s, "map_res = {}", float(self.map_res)).unwrap();
        if let Some(p) = &self.prior {
            writeln!(s, "{}", prior_line(p)).unwrap();
        }
        writeln!(s).unwrap();
        writeln!(s, "[training]").unwrap();
        for n in &t.notes {
            writeln!(s, "# {n}").unwrap();
        }
        writeln!(s, "command = {}", q(&t.command)).unwrap();
        writeln!(s, "seed = {}", t.seed).unwrap();
        writeln!(s, "loss = {}", q(&t.loss)).unwrap();
        writeln!(s, "beta = {}", float(t.beta)).unwrap();
        writeln!(s, "sampling = {}", q(&t.sampling)).unwrap();
        writeln!(s, "samples = {}", t.samples).unwrap();
        writeln!(s, "rounds = {}", t.rounds).unwrap();
        writeln!(s, "epochs = {}", float((t.epochs * 100.0).round() / 100.0)).unwrap();
        writeln!(s, "houses = {}", list(&t.houses)).unwrap();
        writeln!(s, "held_out_house = {}", q(&t.held_out_house)).unwrap();
        writeln!(
            s,
            "wall_time_s = {}",
            float((t.wall_time_s * 10.0).round() / 10.0)
        )
        .unwrap();
        writeln!(
            s,
            "samples_per_s = {}",
            float((t.samples_per_s * 100.0).round() / 100.0)
        )
        .unwrap();
        writeln!(s, "parameters = {}", t.parameters).unwrap();
        writeln!(s, "loss_curve = {}", q(&t.loss_curve)).unwrap();
        writeln!(s).unwrap();
        writeln!(s, "[training.held_out]").unwrap();
        let missing: Vec<&str> = t
            .per_class_ap
            .iter()
            .filter(|(_, a)| a.is_none())
            .map(|(c, _)| c.as_str())
            .collect();
        if !missing.is_empty() {
            writeln!(
                s,
                "# no positive cell in the held-out samples (AP undefined): {}",
                missing.join(", ")
            )
            .unwrap();
        }
        writeln!(s, "bce = {}", float((t.held_out_bce * 1e6).round() / 1e6)).unwrap();
        let aps: Vec<String> = t
            .per_class_ap
            .iter()
            .filter_map(|(c, a)| {
                a.map(|a| format!("{} = {}", key(c), float((a * 1e4).round() / 1e4)))
            })
            .collect();
        writeln!(s, "per_class_ap = {{ {} }}", aps.join(", ")).unwrap();
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_card_is_valid_toml_with_the_contract_keys() {
        let classes = Classes {
            input: vec!["chair".into(), "mug".into(), "dining_table".into()],
            output: vec!["chair".into(), "mug".into()],
            output_ids: vec![0, 1],
            output_small: vec![false, true],
        };
        let card = Card {
            name: "contextual".into(),
            onnx: "contextual.onnx".into(),
            description: "a \"quoted\" description".into(),
            context_input: "map".into(),
            classes,
            context_res: 0.05,
            map_res: 0.05,
            prior: Some(vec![0.25, 0.001]),
            training: TrainingInfo {
                command: "contextual-train --out 'a b'".into(),
                seed: 3,
                loss: "size_normalised_bce".into(),
                beta: 1.0,
                sampling: "priority".into(),
                samples: 100,
                rounds: 2,
                epochs: 0.5,
                houses: vec!["train_00".into()],
                held_out_house: "train_07".into(),
                wall_time_s: 12.34,
                samples_per_s: 5.678,
                parameters: 1000,
                loss_curve: "contextual_loss.png".into(),
                held_out_bce: 0.01,
                per_class_ap: vec![("chair".into(), Some(0.5)), ("mug".into(), None)],
                notes: vec!["a note".into()],
            },
        };
        let text = card.to_toml();
        let v: toml::Value = toml::from_str(&text).unwrap();
        assert_eq!(v["format"].as_integer(), Some(1));
        assert_eq!(v["pretrained"].as_bool(), Some(false));
        assert_eq!(
            v["inputs"]["context"]["shape"].as_array().unwrap()[1].as_integer(),
            Some(3)
        );
        assert_eq!(v["outputs"]["logits"]["name"].as_str(), Some("logits"));
        assert_eq!(v["map"]["output_classes"].as_array().unwrap().len(), 2);
        assert_eq!(v["map"]["context_res"].as_float(), Some(0.05));
        let t = &v["training"];
        assert_eq!(t["beta"].as_float(), Some(1.0));
        assert_eq!(t["command"].as_str(), Some("contextual-train --out 'a b'"));
        assert_eq!(t["held_out"]["per_class_ap"]["chair"].as_float(), Some(0.5));
        assert!(t["held_out"]["per_class_ap"].get("mug").is_none());
        assert!(text.contains("AP undefined): mug"));
        assert_eq!(v["description"].as_str(), Some("a \"quoted\" description"));
        assert_eq!(
            v["map"]["prior"].as_array().unwrap()[1].as_float(),
            Some(0.001)
        );
        // Replacing the prior keeps everything else.
        let t2 = with_prior(&text, &[0.5, 0.002]);
        let v2: toml::Value = toml::from_str(&t2).unwrap();
        assert_eq!(
            v2["map"]["prior"].as_array().unwrap()[0].as_float(),
            Some(0.5)
        );
        assert_eq!(v2["training"], v["training"]);
        assert_eq!(v2["map"]["output_classes"], v["map"]["output_classes"]);
        assert!(t2.contains("map_res = 0.05\nprior = ["), "{t2}");
        assert!(t2.contains("\n\n[training]"));
        // And adds one where there was none.
        let mut c2 = card.clone();
        c2.prior = None;
        let t3 = with_prior(&c2.to_toml(), &[0.5, 0.002]);
        let v3: toml::Value = toml::from_str(&t3).unwrap();
        assert_eq!(v3["map"]["prior"], v2["map"]["prior"]);
    }
}
