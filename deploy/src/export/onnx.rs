//! The acting policy as an ONNX graph: the observation normaliser (`Sub`, `Div`, `Clip`), then a `Gemm`
//! per dense layer with `Elu` (α = 1) between them, as `hover_core::policy::MlpPolicy::forward` computes.
//! Input `observations` `[batch, inputs]` float, output `actions` `[batch, outputs]` float; opset 13.

use hover_core::policy::normalizer::normalizer_denominator;
use hover_core::policy::PolicyWeights;
use prost::Message;

use super::onnx_proto::attribute_proto::AttributeType;
use super::onnx_proto::tensor_proto::DataType;
use super::onnx_proto::tensor_shape_proto::{dimension, Dimension};
use super::onnx_proto::{
    type_proto, AttributeProto, GraphProto, ModelProto, NodeProto, OperatorSetIdProto, TensorProto, TensorShapeProto,
    TypeProto, ValueInfoProto,
};

/// The graph's input name.
pub const INPUT: &str = "observations";
/// The graph's output name.
pub const OUTPUT: &str = "actions";
/// The ONNX operator set the graph is written against.
pub const OPSET: i64 = 13;
/// ONNX IR version 8 (ONNX 1.10 and later read it).
pub const IR_VERSION: i64 = 8;

fn tensor(name: &str, dims: &[usize], values: &[f32]) -> TensorProto {
    TensorProto {
        dims: dims.iter().map(|&d| d as i64).collect(),
        data_type: Some(DataType::Float as i32),
        name: Some(name.to_string()),
        raw_data: Some(values.iter().flat_map(|v| v.to_le_bytes()).collect()),
        ..Default::default()
    }
}

fn node(op_type: &str, name: &str, inputs: &[&str], output: &str, attribute: Vec<AttributeProto>) -> NodeProto {
    NodeProto {
        input: inputs.iter().map(|s| s.to_string()).collect(),
        output: vec![output.to_string()],
        name: Some(name.to_string()),
        op_type: Some(op_type.to_string()),
        attribute,
        ..Default::default()
    }
}

fn value_info(name: &str, width: usize) -> ValueInfoProto {
    let dimension = |value| Dimension {
        value: Some(value),
        ..Default::default()
    };
    let dims = vec![
        dimension(dimension::Value::DimParam("batch".into())),
        dimension(dimension::Value::DimValue(width as i64)),
    ];
    ValueInfoProto {
        name: Some(name.to_string()),
        r#type: Some(TypeProto {
            value: Some(type_proto::Value::TensorType(type_proto::Tensor {
                elem_type: Some(DataType::Float as i32),
                shape: Some(TensorShapeProto { dim: dims }),
            })),
            ..Default::default()
        }),
        ..Default::default()
    }
}

/// The ONNX model of validated `weights`.
pub fn onnx_model(weights: &PolicyWeights, doc: &str) -> ModelProto {
    let inputs = weights.input_size();
    let mut initializer = vec![
        tensor("normalizer.mean", &[inputs], &weights.normalizer_mean),
        // sqrt(var + ε) computed in f32 by the one definition the Rust forward pass uses.
        tensor(
            "normalizer.denominator",
            &[inputs],
            &normalizer_denominator(&weights.normalizer_var, weights.obs_epsilon),
        ),
        tensor("normalizer.clip_min", &[], &[-weights.obs_clip]),
        tensor("normalizer.clip_max", &[], &[weights.obs_clip]),
    ];
    let mut nodes = vec![
        node("Sub", "normalizer/sub", &[INPUT, "normalizer.mean"], "centred", vec![]),
        node(
            "Div",
            "normalizer/div",
            &["centred", "normalizer.denominator"],
            "scaled",
            vec![],
        ),
        node(
            "Clip",
            "normalizer/clip",
            &["scaled", "normalizer.clip_min", "normalizer.clip_max"],
            "normalized",
            vec![],
        ),
    ];
    let mut current = "normalized".to_string();
    let last = weights.layers.len() - 1;
    for (i, layer) in weights.layers.iter().enumerate() {
        let (w, b) = (format!("layers.{i}.weight"), format!("layers.{i}.bias"));
        initializer.push(tensor(&w, &[layer.outputs, layer.inputs], &layer.weight));
        initializer.push(tensor(&b, &[layer.outputs], &layer.bias));
        let linear = if i == last {
            OUTPUT.to_string()
        } else {
            format!("layers.{i}.linear")
        };
        let trans_b = AttributeProto {
            name: Some("transB".into()),
            i: Some(1),
            r#type: Some(AttributeType::Int as i32),
            ..Default::default()
        };
        nodes.push(node(
            "Gemm",
            &format!("layers.{i}/gemm"),
            &[current.as_str(), w.as_str(), b.as_str()],
            &linear,
            vec![trans_b],
        ));
        current = linear;
        if i != last {
            let activated = format!("layers.{i}.elu");
            let alpha = AttributeProto {
                name: Some("alpha".into()),
                f: Some(1.0),
                r#type: Some(AttributeType::Float as i32),
                ..Default::default()
            };
            nodes.push(node(
                "Elu",
                &format!("layers.{i}/elu"),
                &[current.as_str()],
                &activated,
                vec![alpha],
            ));
            current = activated;
        }
    }
    ModelProto {
        ir_version: Some(IR_VERSION),
        producer_name: Some("hover-deploy".into()),
        producer_version: Some(env!("CARGO_PKG_VERSION").into()),
        doc_string: Some(doc.to_string()),
        graph: Some(GraphProto {
            node: nodes,
            name: Some("hover_policy".into()),
            initializer,
            input: vec![value_info(INPUT, inputs)],
            output: vec![value_info(OUTPUT, weights.output_size())],
            ..Default::default()
        }),
        // The default domain, `ai.onnx`, is the empty string.
        opset_import: vec![OperatorSetIdProto {
            domain: Some(String::new()),
            version: Some(OPSET),
        }],
        ..Default::default()
    }
}

/// The serialised ONNX file of `weights`.
pub fn onnx_bytes(weights: &PolicyWeights, doc: &str) -> Vec<u8> {
    onnx_model(weights, doc).encode_to_vec()
}
