use super::format;
use super::*;

/// 2 → 2 (ELU) → 1 with hand-picked numbers.
fn tiny_weights() -> PolicyWeights {
    PolicyWeights {
        layers: vec![
            DenseWeights {
                inputs: 2,
                outputs: 2,
                weight: vec![1.0, -1.0, 0.5, 2.0],
                bias: vec![0.0, -1.0],
            },
            DenseWeights {
                inputs: 2,
                outputs: 1,
                weight: vec![2.0, 1.0],
                bias: vec![0.5],
            },
        ],
        normalizer_mean: vec![1.0, 0.0],
        normalizer_var: vec![4.0, 1.0],
        obs_clip: 5.0,
        obs_epsilon: 0.0,
        log_std: Some(vec![-0.5]),
    }
}

#[test]
fn forward_matches_hand_computation() {
    let policy = MlpPolicy::from_weights(tiny_weights()).unwrap();
    // Row 0: x = (3, 1) → normalised ((3−1)/2, 1/1) = (1, 1);
    //   hidden pre = (1·1 − 1·1 + 0, 0.5·1 + 2·1 − 1) = (0, 1.5) → ELU (0, 1.5); out = 2·0 + 1·1.5 + 0.5 = 2.
    // Row 1: x = (1, −1) → (0, −1); pre = (1, −2 − 1) = (1, −3) → ELU (1, e⁻³ − 1); out = 2 + e⁻³ − 1 + 0.5.
    // Row 2: x = (100, 0) → (49.5 clipped to 5, 0); pre = (5, 2.5 − 1) = (5, 1.5); out = 10 + 1.5 + 0.5 = 12.
    let out = policy.forward(&[3.0, 1.0, 1.0, -1.0, 100.0, 0.0], 3).unwrap();
    let expected = [2.0, 2.0 + (-3.0f32).exp_m1() + 0.5, 12.0];
    for (o, e) in out.iter().zip(expected) {
        assert!((o - e).abs() < 1e-6, "{out:?} vs {expected:?}");
    }
}

#[test]
fn safetensors_round_trip_preserves_weights() {
    let weights = tiny_weights();
    let bytes = weights.to_safetensors().unwrap();
    assert_eq!(bytes, weights.to_safetensors().unwrap(), "encoding is deterministic");
    assert_eq!(PolicyWeights::from_safetensors(&bytes).unwrap(), weights);
    let policy = MlpPolicy::from_safetensors(&bytes).unwrap();
    assert_eq!(policy.log_std(), Some(&[-0.5f32][..]));
    assert_eq!((policy.input_size(), policy.output_size()), (2, 1));
}

#[test]
fn truncated_file_is_a_safetensors_error() {
    let bytes = tiny_weights().to_safetensors().unwrap();
    for cut in [0, 7, 20, bytes.len() - 1] {
        let err = MlpPolicy::from_safetensors(&bytes[..cut]).unwrap_err();
        assert!(matches!(err, PolicyError::Safetensors(_)), "cut {cut}: {err}");
    }
}

fn encode_raw(tensors: Vec<(&str, safetensors::Dtype, Vec<usize>, Vec<u8>)>) -> Vec<u8> {
    let views: Vec<_> = tensors
        .iter()
        .map(|(name, dtype, shape, data)| {
            (
                *name,
                safetensors::tensor::TensorView::new(*dtype, shape.clone(), data).unwrap(),
            )
        })
        .collect();
    let metadata = std::collections::HashMap::from([(format::KEY_FORMAT.to_owned(), format::FORMAT.to_owned())]);
    safetensors::serialize(views, Some(metadata)).unwrap()
}

fn floats(n: usize) -> Vec<u8> {
    vec![0u8; 4 * n]
}

#[test]
fn missing_tensor_is_named() {
    use safetensors::Dtype::F32;
    let bytes = encode_raw(vec![
        ("layers.0.weight", F32, vec![1, 2], floats(2)),
        ("normalizer.mean", F32, vec![2], floats(2)),
    ]);
    let err = MlpPolicy::from_safetensors(&bytes).unwrap_err();
    assert!(
        matches!(&err, PolicyError::MissingTensor { name } if name == "layers.0.bias"),
        "{err}"
    );
}

#[test]
fn wrong_dtype_is_named() {
    use safetensors::Dtype::{F32, F64};
    let bytes = encode_raw(vec![
        ("layers.0.weight", F64, vec![1, 2], vec![0u8; 16]),
        ("layers.0.bias", F32, vec![1], floats(1)),
    ]);
    let err = MlpPolicy::from_safetensors(&bytes).unwrap_err();
    assert!(
        matches!(&err, PolicyError::WrongDtype { name, .. } if name == "layers.0.weight"),
        "{err}"
    );
}

#[test]
fn wrong_shape_is_named() {
    use safetensors::Dtype::F32;
    // Layer 1 expects 3 inputs but layer 0 gives 2.
    let bytes = encode_raw(vec![
        ("layers.0.weight", F32, vec![2, 2], floats(4)),
        ("layers.0.bias", F32, vec![2], floats(2)),
        ("layers.1.weight", F32, vec![1, 3], floats(3)),
        ("layers.1.bias", F32, vec![1], floats(1)),
        ("normalizer.mean", F32, vec![2], floats(2)),
        ("normalizer.var", F32, vec![2], floats(2)),
        ("normalizer.clip", F32, vec![1], floats(1)),
        ("normalizer.epsilon", F32, vec![1], floats(1)),
    ]);
    let err = MlpPolicy::from_safetensors(&bytes).unwrap_err();
    assert!(
        matches!(&err, PolicyError::WrongShape { name, .. } if name == "layers.1.weight"),
        "{err}"
    );
}

#[test]
fn foreign_file_is_rejected_by_metadata() {
    let views: Vec<(&str, safetensors::tensor::TensorView<'_>)> = Vec::new();
    let bytes = safetensors::serialize(views, None).unwrap();
    let err = MlpPolicy::from_safetensors(&bytes).unwrap_err();
    assert!(matches!(err, PolicyError::Metadata { key: "format", .. }), "{err}");
}

#[test]
fn non_finite_weight_is_rejected() {
    let mut weights = tiny_weights();
    weights.layers[1].weight[1] = f32::NAN;
    let err = MlpPolicy::from_weights(weights).unwrap_err();
    assert!(
        matches!(&err, PolicyError::NonFinite { name, index: 1 } if name == "layers.1.weight"),
        "{err}"
    );
}

#[test]
fn wrong_observation_length_is_an_error() {
    let policy = MlpPolicy::from_weights(tiny_weights()).unwrap();
    let err = policy.forward(&[1.0, 2.0, 3.0], 2).unwrap_err();
    assert!(
        matches!(
            err,
            PolicyError::InputSize {
                batch: 2,
                input: 2,
                found: 3
            }
        ),
        "{err}"
    );
}

#[test]
fn forward_into_reuses_scratch_with_identical_results() {
    let policy = MlpPolicy::from_weights(tiny_weights()).unwrap();
    let obs = [3.0, 1.0, 1.0, -1.0];
    let mut scratch = ForwardScratch::default();
    let mut first = vec![0.0; 2];
    let mut second = vec![0.0; 2];
    policy.forward_into(&obs, 2, &mut first, &mut scratch).unwrap();
    policy.forward_into(&obs, 2, &mut second, &mut scratch).unwrap();
    assert_eq!(first, second);
    assert_eq!(first, policy.forward(&obs, 2).unwrap());
}

#[test]
fn batched_and_single_row_paths_agree() {
    let policy = MlpPolicy::from_weights(tiny_weights()).unwrap();
    let obs: Vec<f32> = (0..16).map(|i| (i as f32 * 0.37).sin() * 3.0).collect();
    let batched = policy.forward(&obs, 8).unwrap();
    for (row, expected) in obs.chunks_exact(2).zip(&batched) {
        let single = policy.forward(row, 1).unwrap();
        assert!((single[0] - expected).abs() < 1e-6, "{single:?} vs {expected}");
    }
}
