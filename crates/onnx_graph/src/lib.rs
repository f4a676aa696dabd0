//! `onnx_graph` — write ONNX models without Python.
//!
//! A [`Graph`] collects float32 inputs, initializers (weights), nodes and outputs and
//! serialises them as an ONNX `ModelProto` (IR version 9, default-domain opset 17,
//! which ONNX Runtime 1.32 runs). It checks what it can check without an operator
//! library: every node input and graph output names a value that exists, and no
//! value is defined twice — so a mistake is an error at build time, not a puzzling
//! message from the runtime later. Operator semantics (shapes, attributes) are
//! ONNX Runtime's to check when it loads the file.
//!
//! ```
//! use onnx_graph::{Attr, Graph};
//! let mut g = Graph::new("tiny");
//! let x = g.input("x", &[1, 1, 4, 4]);
//! let w = g.init_f32("w", &[2, 1, 3, 3], &[0.0; 18]);
//! let y = g.op("Conv", &[&x, &w], &[Attr::ints("pads", &[1, 1, 1, 1])]);
//! g.node("Relu", &[&y], &["y"], &[]);
//! g.output("y", &[1, 2, 4, 4]);
//! let bytes = g.to_bytes().unwrap();
//! assert!(bytes.len() > 100);
//! ```

use std::collections::HashSet;
use std::fmt;
use std::path::Path;

use onnx_protobuf::{
    attribute_proto::AttributeType, tensor_proto::DataType, tensor_shape_proto, type_proto,
    AttributeProto, GraphProto, Message, ModelProto, NodeProto, OperatorSetIdProto,
    StringStringEntryProto, TensorProto, TensorShapeProto, TypeProto, ValueInfoProto,
};

/// ONNX IR version written (ONNX 1.15+).
pub const IR_VERSION: i64 = 9;
/// Default-domain operator set written.
pub const OPSET: i64 = 17;

/// A node attribute.
#[derive(Debug, Clone, PartialEq)]
pub struct Attr {
    name: String,
    value: AttrValue,
}

#[derive(Debug, Clone, PartialEq)]
enum AttrValue {
    Int(i64),
    Ints(Vec<i64>),
    Float(f32),
    String(String),
}

impl Attr {
    pub fn int(name: &str, v: i64) -> Attr {
        Attr {
            name: name.into(),
            value: AttrValue::Int(v),
        }
    }
    pub fn ints(name: &str, v: &[i64]) -> Attr {
        Attr {
            name: name.into(),
            value: AttrValue::Ints(v.to_vec()),
        }
    }
    pub fn float(name: &str, v: f32) -> Attr {
        Attr {
            name: name.into(),
            value: AttrValue::Float(v),
        }
    }
    pub fn string(name: &str, v: &str) -> Attr {
        Attr {
            name: name.into(),
            value: AttrValue::String(v.into()),
        }
    }

    fn proto(&self) -> AttributeProto {
        let mut a = AttributeProto::new();
        a.name = self.name.clone();
        match &self.value {
            AttrValue::Int(v) => {
                a.type_ = AttributeType::INT.into();
                a.i = *v;
            }
            AttrValue::Ints(v) => {
                a.type_ = AttributeType::INTS.into();
                a.ints = v.clone();
            }
            AttrValue::Float(v) => {
                a.type_ = AttributeType::FLOAT.into();
                a.f = *v;
            }
            AttrValue::String(v) => {
                a.type_ = AttributeType::STRING.into();
                a.s = v.as_bytes().to_vec();
            }
        }
        a
    }
}

/// What went wrong building or writing a graph.
#[derive(Debug, Clone, PartialEq)]
pub enum GraphError {
    /// A node input or graph output names no input, initializer or node output.
    Undefined {
        value: String,
        used_by: String,
    },
    /// Two definitions of one value name.
    Redefined {
        value: String,
    },
    /// An initializer's data length is not the product of its dims.
    BadInitializer {
        name: String,
        dims: Vec<i64>,
        len: usize,
    },
    Io {
        path: String,
        message: String,
    },
    Encode(String),
}

impl fmt::Display for GraphError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            GraphError::Undefined { value, used_by } => {
                write!(f, "value `{value}` used by {used_by} is never defined")
            }
            GraphError::Redefined { value } => write!(f, "value `{value}` is defined twice"),
            GraphError::BadInitializer { name, dims, len } => {
                write!(f, "initializer `{name}` has dims {dims:?} but {len} values")
            }
            GraphError::Io { path, message } => write!(f, "writing {path}: {message}"),
            GraphError::Encode(m) => write!(f, "encoding the model: {m}"),
        }
    }
}

impl std::error::Error for GraphError {}

/// An ONNX graph under construction.
#[derive(Debug, Clone)]
pub struct Graph {
    name: String,
    inputs: Vec<ValueInfoProto>,
    outputs: Vec<ValueInfoProto>,
    initializers: Vec<TensorProto>,
    nodes: Vec<NodeProto>,
    metadata: Vec<(String, String)>,
    defined: HashSet<String>,
    errors: Vec<GraphError>,
    counter: usize,
}

fn value_info(name: &str, shape: &[i64]) -> ValueInfoProto {
    let mut shp = TensorShapeProto::new();
    shp.dim = shape
        .iter()
        .map(|&d| {
            let mut dim = tensor_shape_proto::Dimension::new();
            dim.value = Some(tensor_shape_proto::dimension::Value::DimValue(d));
            dim
        })
        .collect();
    let mut t = type_proto::Tensor::new();
    t.elem_type = DataType::FLOAT as i32;
    t.shape = Some(shp).into();
    let mut tp = TypeProto::new();
    tp.value = Some(type_proto::Value::TensorType(t));
    let mut v = ValueInfoProto::new();
    v.name = name.into();
    v.type_ = Some(tp).into();
    v
}

impl Graph {
    pub fn new(name: &str) -> Graph {
        Graph {
            name: name.into(),
            inputs: Vec::new(),
            outputs: Vec::new(),
            initializers: Vec::new(),
            nodes: Vec::new(),
            metadata: Vec::new(),
            defined: HashSet::new(),
            errors: Vec::new(),
            counter: 0,
        }
    }

    fn define(&mut self, name: &str) {
        if !self.defined.insert(name.to_string()) {
            self.errors
                .push(GraphError::Redefined { value: name.into() });
        }
    }

    /// A float32 graph input of a fixed shape; returns its name.
    pub fn input(&mut self, name: &str, shape: &[i64]) -> String {
        self.define(name);
        self.inputs.push(value_info(name, shape));
        name.into()
    }

    /// A float32 initializer (row-major data); returns its name.
    pub fn init_f32(&mut self, name: &str, dims: &[i64], data: &[f32]) -> String {
        self.check_len(name, dims, data.len());
        self.define(name);
        let mut t = TensorProto::new();
        t.name = name.into();
        t.dims = dims.to_vec();
        t.data_type = DataType::FLOAT as i32;
        t.raw_data = data.iter().flat_map(|v| v.to_le_bytes()).collect();
        self.initializers.push(t);
        name.into()
    }

    /// An int64 initializer (shapes, slice bounds, axes); returns its name.
    pub fn init_i64(&mut self, name: &str, dims: &[i64], data: &[i64]) -> String {
        self.check_len(name, dims, data.len());
        self.define(name);
        let mut t = TensorProto::new();
        t.name = name.into();
        t.dims = dims.to_vec();
        t.data_type = DataType::INT64 as i32;
        t.raw_data = data.iter().flat_map(|v| v.to_le_bytes()).collect();
        self.initializers.push(t);
        name.into()
    }

    fn check_len(&mut self, name: &str, dims: &[i64], len: usize) {
        let n: i64 = dims.iter().product();
        if n < 0 || n as usize != len {
            self.errors.push(GraphError::BadInitializer {
                name: name.into(),
                dims: dims.to_vec(),
                len,
            });
        }
    }

    /// A node with explicitly named outputs.
    pub fn node(&mut self, op: &str, inputs: &[&str], outputs: &[&str], attrs: &[Attr]) {
        let label = format!("node {} ({op})", self.nodes.len());
        for i in inputs {
            // ONNX marks an omitted optional input with the empty name.
            if !i.is_empty() && !self.defined.contains(*i) {
                self.errors.push(GraphError::Undefined {
                    value: i.to_string(),
                    used_by: label.clone(),
                });
            }
        }
        for o in outputs {
            self.define(o);
        }
        let mut n = NodeProto::new();
        n.op_type = op.into();
        n.name = format!("{op}_{}", self.nodes.len());
        n.input = inputs.iter().map(|s| s.to_string()).collect();
        n.output = outputs.iter().map(|s| s.to_string()).collect();
        n.attribute = attrs.iter().map(Attr::proto).collect();
        self.nodes.push(n);
    }

    /// A single-output node whose output gets a fresh name, returned.
    pub fn op(&mut self, op: &str, inputs: &[&str], attrs: &[Attr]) -> String {
        let out = loop {
            self.counter += 1;
            let name = format!("{}_{}", op.to_lowercase(), self.counter);
            if !self.defined.contains(&name) {
                break name;
            }
        };
        self.node(op, inputs, &[&out], attrs);
        out
    }

    /// Declare an existing value as a float32 graph output of the given shape.
    pub fn output(&mut self, name: &str, shape: &[i64]) {
        if !self.defined.contains(name) {
            self.errors.push(GraphError::Undefined {
                value: name.into(),
                used_by: "the graph outputs".into(),
            });
        }
        self.outputs.push(value_info(name, shape));
    }

    /// A key/value pair in the model's `metadata_props`.
    pub fn metadata(&mut self, key: &str, value: &str) {
        self.metadata.push((key.into(), value.into()));
    }

    /// The model, or the first construction error.
    pub fn model(&self) -> Result<ModelProto, GraphError> {
        if let Some(e) = self.errors.first() {
            return Err(e.clone());
        }
        let mut g = GraphProto::new();
        g.name = self.name.clone();
        g.input = self.inputs.clone();
        g.output = self.outputs.clone();
        g.initializer = self.initializers.clone();
        g.node = self.nodes.clone();
        let mut opset = OperatorSetIdProto::new();
        opset.domain = String::new();
        opset.version = OPSET;
        let mut m = ModelProto::new();
        m.ir_version = IR_VERSION;
        m.opset_import = vec![opset];
        m.producer_name = "navlab onnx_graph".into();
        m.producer_version = env!("CARGO_PKG_VERSION").into();
        m.graph = Some(g).into();
        m.metadata_props = self
            .metadata
            .iter()
            .map(|(k, v)| {
                let mut e = StringStringEntryProto::new();
                e.key = k.clone();
                e.value = v.clone();
                e
            })
            .collect();
        Ok(m)
    }

    pub fn to_bytes(&self) -> Result<Vec<u8>, GraphError> {
        self.model()?
            .write_to_bytes()
            .map_err(|e| GraphError::Encode(e.to_string()))
    }

    pub fn save(&self, path: &Path) -> Result<(), GraphError> {
        let bytes = self.to_bytes()?;
        std::fs::write(path, bytes).map_err(|e| GraphError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })
    }

    /// Number of float32 parameters in the initializers.
    pub fn parameter_count(&self) -> usize {
        self.initializers
            .iter()
            .filter(|t| t.data_type == DataType::FLOAT as i32)
            .map(|t| t.raw_data.len() / 4)
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_model_round_trips_through_protobuf() {
        let mut g = Graph::new("t");
        let x = g.input("x", &[1, 2]);
        let w = g.init_f32("w", &[3, 2], &[1., 2., 3., 4., 5., 6.]);
        let y = g.op("Gemm", &[&x, &w], &[Attr::int("transB", 1)]);
        g.output(&y, &[1, 3]);
        g.metadata("k", "v");
        let bytes = g.to_bytes().unwrap();
        let m = ModelProto::parse_from_bytes(&bytes).unwrap();
        assert_eq!(m.ir_version, IR_VERSION);
        assert_eq!(m.opset_import[0].version, OPSET);
        let graph = m.graph.as_ref().unwrap();
        assert_eq!(graph.node[0].op_type, "Gemm");
        assert_eq!(graph.node[0].output, vec![y.clone()]);
        assert_eq!(graph.node[0].attribute[0].i, 1);
        let wt = &graph.initializer[0];
        assert_eq!(wt.dims, vec![3, 2]);
        assert_eq!(&wt.raw_data[4..8], &2f32.to_le_bytes());
        assert_eq!(m.metadata_props[0].value, "v");
        assert_eq!(g.parameter_count(), 6);
    }

    #[test]
    fn undefined_and_redefined_values_are_errors() {
        let mut g = Graph::new("t");
        g.input("x", &[1]);
        g.node("Relu", &["nope"], &["y"], &[]);
        assert_eq!(
            g.model().unwrap_err().to_string(),
            "value `nope` used by node 0 (Relu) is never defined"
        );
        let mut g = Graph::new("t");
        g.input("x", &[1]);
        g.init_f32("x", &[1], &[0.0]);
        assert!(matches!(g.model(), Err(GraphError::Redefined { .. })));
        let mut g = Graph::new("t");
        g.init_f32("w", &[2, 2], &[0.0; 3]);
        assert!(g
            .model()
            .unwrap_err()
            .to_string()
            .contains("dims [2, 2] but 3"));
        let mut g = Graph::new("t");
        g.output("z", &[1]);
        assert!(g.model().unwrap_err().to_string().contains("graph outputs"));
    }
}
