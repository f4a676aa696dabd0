// Writes a small Conv → Relu → Gemm model to the path given (for trying a runtime by hand).
use onnx_graph::{Attr, Graph};
fn main() {
    let path = std::env::args().nth(1).expect("usage: tiny OUT.onnx");
    let mut g = Graph::new("tiny");
    let x = g.input("x", &[1, 1, 4, 4]);
    let w: Vec<f32> = (0..18).map(|i| i as f32 * 0.1 - 0.9).collect();
    let w = g.init_f32("w", &[2, 1, 3, 3], &w);
    let b = g.init_f32("b", &[2], &[0.5, -0.5]);
    let y = g.op("Conv", &[&x, &w, &b], &[Attr::ints("pads", &[1, 1, 1, 1])]);
    let r = g.op("Relu", &[&y], &[]);
    let f = g.op("Flatten", &[&r], &[Attr::int("axis", 1)]);
    let gw = g.init_f32("gw", &[3, 32], &vec![0.01; 96]);
    g.node("Gemm", &[&f, &gw], &["out"], &[Attr::int("transB", 1)]);
    g.output("out", &[1, 3]);
    g.save(std::path::Path::new(&path)).unwrap();
}
