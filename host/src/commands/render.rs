//! `navlab render`: the sensors at one pose, written as pictures.

use std::path::PathBuf;

use anyhow::{Context, Result};

use crate::imaging;
use crate::sim::camera::CameraConfig;
use crate::sim::detector::{step_seed, Detections, Detector};
use crate::sim::pose::Pose;
use crate::sim::render::Renderer;
use crate::world::SceneLibrary;

#[derive(clap::Args, Debug)]
pub struct RenderArgs {
    /// House name (see `navlab scenes list`).
    #[arg(long)]
    pub scene: String,
    #[arg(long, allow_negative_numbers = true)]
    pub x: f64,
    #[arg(long, allow_negative_numbers = true)]
    pub y: f64,
    /// Heading, degrees counter-clockwise from +x.
    #[arg(long, allow_negative_numbers = true, default_value_t = 0.0)]
    pub yaw: f64,
    #[arg(long)]
    pub out: PathBuf,
    #[arg(long, default_value_t = 160)]
    pub width: usize,
    #[arg(long, default_value_t = 120)]
    pub height: usize,
    /// Horizontal field of view, degrees.
    #[arg(long, default_value_t = 79.0)]
    pub hfov: f64,
    /// Detector seed.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
}

pub fn render(root: &std::path::Path, a: &RenderArgs) -> Result<()> {
    let lib = SceneLibrary::open(root)?;
    let scene = lib.load(&a.scene)?;
    let cam = CameraConfig {
        width: a.width,
        height: a.height,
        hfov_deg: a.hfov,
        ..CameraConfig::default()
    };
    let renderer = Renderer::new(&scene.solids, &lib.classes, cam)?;
    let detector = Detector::new(lib.detector.clone(), &lib.classes).map_err(anyhow::Error::msg)?;
    let pose = Pose {
        x: a.x,
        y: a.y,
        yaw: a.yaw.to_radians(),
    };
    let mut frame = renderer.new_frame();
    renderer.render(&pose, &mut frame);
    let mut dets = Detections::default();
    detector.detect(
        frame.width,
        frame.height,
        &frame.instance,
        &scene.object_classes,
        step_seed(a.seed, 0),
        &mut dets,
    );
    std::fs::create_dir_all(&a.out)
        .with_context(|| format!("cannot create {}", a.out.display()))?;
    let (w, h) = (frame.width, frame.height);
    imaging::save_rgb(&a.out.join("rgb.png"), w, h, &frame.rgb)?;
    imaging::save_depth_mm(&a.out.join("depth.png"), w, h, &frame.depth)?;
    imaging::save_instances(&a.out.join("instances.png"), w, h, &frame.instance)?;
    let det_img = imaging::detections_image(w, h, &frame.rgb, &dets.labels, &lib.classes);
    imaging::save_image(&a.out.join("detections.png"), &det_img)?;
    if !scene.trav.is_free([a.x, a.y]) {
        eprintln!(
            "note: ({}, {}) is not a free position for the agent",
            a.x, a.y
        );
    }
    println!(
        "wrote rgb.png, depth.png, instances.png, detections.png to {}",
        a.out.display()
    );
    for d in &dets.detections {
        let what = if d.instance == 0 {
            "false positive".to_string()
        } else {
            scene.house.objects[d.instance as usize - 1].id.clone()
        };
        println!(
            "  detected {:<14} conf {:.2}  {:>5} px  ({what})",
            lib.classes.name(d.class),
            d.confidence,
            d.pixels
        );
    }
    Ok(())
}
