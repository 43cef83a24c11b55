//! The exported ONNX graph, accepted by `onnx.checker` and run by ONNX Runtime, computes what
//! `MlpPolicy::forward` computes (max abs error ≤ 1e-5), and the export's other files describe it.

use std::ffi::OsString;
use std::path::Path;

use crate::common;
use hover_actor::env::EnvConfig;
use hover_core::obs::StudentLayout;
use hover_core::policy::{MlpPolicy, PolicyWeights};
use hover_core::robot::RobotModel;
use hover_deploy::export::{export_policy, ExportError};
use hover_tests::interop::Python;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// What ONNX Runtime computes for the model on `observations` (`batch` rows), after `onnx.checker`
/// (full check, shape inference included) accepts it; `None` where the tools are not installed.
fn onnx_runtime_forward(model: &Path, observations: &[f32], batch: usize, inputs: usize) -> Option<Vec<f32>> {
    const SCRIPT: &str = r#"
import sys
import numpy as np
import onnx
import onnxruntime as ort

model, observations, batch, inputs, out = sys.argv[1:6]
onnx.checker.check_model(onnx.load(model), full_check=True)
x = np.fromfile(observations, dtype="<f4").reshape(int(batch), int(inputs))
session = ort.InferenceSession(model, providers=["CPUExecutionProvider"])
(y,) = session.run(None, {session.get_inputs()[0].name: x})
np.ascontiguousarray(y, dtype="<f4").tofile(out)
"#;
    let python = Python::find("the_onnx_export_computes_the_rust_forward_pass")?;
    let dir = tempfile::tempdir().unwrap();
    let (obs_path, out_path) = (dir.path().join("observations.f32"), dir.path().join("actions.f32"));
    let bytes: Vec<u8> = observations.iter().flat_map(|v| v.to_le_bytes()).collect();
    std::fs::write(&obs_path, bytes).unwrap();
    let (batch, inputs) = (OsString::from(batch.to_string()), OsString::from(inputs.to_string()));
    python.run(
        SCRIPT,
        &[
            model.as_os_str(),
            obs_path.as_os_str(),
            &batch,
            &inputs,
            out_path.as_os_str(),
        ],
    );
    let out = std::fs::read(&out_path).unwrap();
    Some(
        out.chunks_exact(4)
            .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
            .collect(),
    )
}

/// Observations spread wide enough that the normaliser's clip and both ELU branches are exercised.
fn observations(seed: u64, batch: usize, inputs: usize) -> Vec<f32> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..batch * inputs).map(|_| rng.random_range(-12.0..12.0)).collect()
}

#[test]
fn the_onnx_export_computes_the_rust_forward_pass() {
    let model = RobotModel::h1();
    let inputs = StudentLayout::new(&model).student.len();
    let weights = common::policies::random_weights(3, inputs, &[64, 32], model.num_joints(), 2.0);
    let policy = MlpPolicy::from_weights(weights.clone()).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let files = export_policy(&weights, &model, &EnvConfig::default(), dir.path()).unwrap();

    let batch = 8;
    let obs = observations(11, batch, inputs);
    let expected = policy.forward(&obs, batch).unwrap();
    let Some(got) = onnx_runtime_forward(&files.onnx, &obs, batch, inputs) else {
        return;
    };
    assert_eq!(got.len(), expected.len());
    let max_error = got
        .iter()
        .zip(&expected)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0f32, f32::max);
    assert!(max_error <= 1e-5, "max abs error {max_error}");
    // The outputs are not trivially small: the comparison means something.
    assert!(expected.iter().any(|v| v.abs() > 0.1));

    let reread = PolicyWeights::from_safetensors(&std::fs::read(&files.safetensors).unwrap()).unwrap();
    assert_eq!(reread, weights, "policy.safetensors round-trips the weights");
}

#[test]
fn layout_json_describes_the_student_observation_slices() {
    let model = RobotModel::h1();
    let student = StudentLayout::new(&model);
    let weights = common::policies::random_weights(4, student.student.len(), &[8], model.num_joints(), 1.0);
    let dir = tempfile::tempdir().unwrap();
    let files = export_policy(&weights, &model, &EnvConfig::default(), dir.path()).unwrap();
    let layout: serde_json::Value = serde_json::from_slice(&std::fs::read(&files.layout).unwrap()).unwrap();
    assert_eq!(layout["observation"]["size"], 1782);
    let slices = layout["observation"]["slices"].as_array().unwrap();
    let names: Vec<&str> = slices.iter().map(|s| s["name"].as_str().unwrap()).collect();
    let expected: Vec<&str> = student.student.slices.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(names, expected);
    let mut end = 0;
    for s in slices {
        assert_eq!(s["start"].as_u64().unwrap() as usize, end, "slices are contiguous");
        end += s["len"].as_u64().unwrap() as usize;
    }
    assert_eq!(end, 1782);
    assert_eq!(layout["command_elements"].as_array().unwrap().len(), 49);
    assert_eq!(layout["mask"]["size"], 49);
    assert_eq!(layout["command_values"]["size"], 95);
    assert_eq!(layout["history"]["frames"], 25);
    assert_eq!(layout["history"]["frame_size"], 63);
    let joints = layout["joints"].as_array().unwrap();
    let joint_names: Vec<&str> = joints.iter().map(|j| j["name"].as_str().unwrap()).collect();
    let model_names: Vec<&str> = model.joints.iter().map(|j| j.name.as_str()).collect();
    assert_eq!(joint_names, model_names);
    assert_eq!(layout["action"]["scale"], 0.25);
    assert_eq!(layout["action"]["control_period_s"], 0.02);
}

#[test]
fn a_policy_of_another_shape_is_refused() {
    let model = RobotModel::h1();
    let weights = common::policies::random_weights(5, 913, &[8], model.num_joints(), 1.0);
    let dir = tempfile::tempdir().unwrap();
    let error = export_policy(&weights, &model, &EnvConfig::default(), dir.path()).unwrap_err();
    assert!(
        matches!(
            error,
            ExportError::InputSize {
                expected: 1782,
                found: 913
            }
        ),
        "{error}"
    );
    assert!(!dir.path().join("model.onnx").exists());
}
