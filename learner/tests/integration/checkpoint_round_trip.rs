//! Save then load restores everything: the next update after loading equals, bit for bit, the update the
//! original learner makes.

use crate::common::{collect_rollout, small_ppo_config, temporary_dir, SMALL_DIMS};
use hover_learner::{
    Checkpoint, DaggerConfig, DaggerDims, DaggerLearner, DeviceChoice, DistillationBatch, PpoConfig, PpoLearner,
};

#[test]
fn ppo_update_after_load_equals_update_without_save_and_load() {
    ppo_round_trip(false, "ppo-round-trip");
}

#[test]
fn ppo_with_value_normalization_resumes_its_return_statistics() {
    ppo_round_trip(true, "ppo-value-norm-round-trip");
}

fn ppo_round_trip(value_normalization: bool, name: &str) {
    let config = PpoConfig {
        value_normalization,
        ..small_ppo_config(11)
    };
    let mut original = PpoLearner::new(config, SMALL_DIMS).unwrap();
    let first = collect_rollout(&mut original, 4, 16, 1);
    original.update(&first).unwrap();

    let dir = temporary_dir(name);
    original.checkpoint().unwrap().write_to_dir(&dir).unwrap();
    let mut restored = PpoLearner::from_checkpoint(&Checkpoint::read_from_dir(&dir).unwrap()).unwrap();
    assert_eq!(restored.iteration(), 1);
    assert_eq!(restored.learning_rate(), original.learning_rate());
    assert_eq!(
        restored.parameters_by_name().unwrap(),
        original.parameters_by_name().unwrap()
    );
    assert_eq!(
        restored.export_acting_policy().unwrap(),
        original.export_acting_policy().unwrap()
    );

    // Acting draws the same noise (the acting generator is restored) ...
    let second_original = collect_rollout(&mut original, 4, 16, 2);
    let second_restored = collect_rollout(&mut restored, 4, 16, 2);
    assert_eq!(second_original, second_restored);
    // ... and the update shuffles, steps Adam and adapts the rate identically.
    let stats_original = original.update(&second_original).unwrap();
    let stats_restored = restored.update(&second_restored).unwrap();
    assert_eq!(stats_original, stats_restored);
    assert_eq!(
        original.parameters_by_name().unwrap(),
        restored.parameters_by_name().unwrap()
    );
    // The complete state, Adam moments, normalisers and generators included, is byte-identical.
    assert_eq!(
        original.checkpoint().unwrap().tensors,
        restored.checkpoint().unwrap().tensors
    );
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn dagger_update_after_load_equals_update_without_save_and_load() {
    let config = DaggerConfig {
        seed: 5,
        device: DeviceChoice::Cpu,
        hidden: vec![16, 16],
        ..DaggerConfig::default()
    };
    let dims = DaggerDims {
        observations: 5,
        actions: 2,
    };
    let batch = |offset: usize| DistillationBatch {
        samples: 32,
        observations: (0..32 * 5)
            .map(|i| (((i + offset) * 37 % 19) as f32) / 5.0 - 1.0)
            .collect(),
        oracle_actions: (0..32 * 2).map(|i| (((i + offset) * 13 % 7) as f32) / 7.0).collect(),
    };
    let mut original = DaggerLearner::new(config, dims).unwrap();
    original.update(&batch(0)).unwrap();

    let dir = temporary_dir("dagger-round-trip");
    original.checkpoint().unwrap().write_to_dir(&dir).unwrap();
    let mut restored = DaggerLearner::from_checkpoint(&Checkpoint::read_from_dir(&dir).unwrap()).unwrap();
    assert_eq!(restored.iteration(), 1);
    assert_eq!(
        restored.parameters_by_name().unwrap(),
        original.parameters_by_name().unwrap()
    );

    let stats_original = original.update(&batch(3)).unwrap();
    let stats_restored = restored.update(&batch(3)).unwrap();
    assert_eq!(stats_original, stats_restored);
    assert_eq!(
        original.checkpoint().unwrap().tensors,
        restored.checkpoint().unwrap().tensors
    );
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn checkpoint_saved_for_cuda_resumes_on_the_cpu_when_asked() {
    let mut learner = PpoLearner::new(small_ppo_config(3), SMALL_DIMS).unwrap();
    let rollout = collect_rollout(&mut learner, 4, 16, 1);
    learner.update(&rollout).unwrap();
    let mut checkpoint = learner.checkpoint().unwrap();
    checkpoint.manifest.config["device"] = serde_json::json!("cuda");
    if !tch::Cuda::is_available() {
        let error = PpoLearner::from_checkpoint(&checkpoint).unwrap_err().to_string();
        assert!(error.to_lowercase().contains("cuda"), "{error}");
    }
    let restored = PpoLearner::from_checkpoint_on(&checkpoint, Some(DeviceChoice::Cpu)).unwrap();
    assert_eq!(restored.device(), tch::Device::Cpu);
    assert_eq!(
        restored.parameters_by_name().unwrap(),
        learner.parameters_by_name().unwrap()
    );
}
