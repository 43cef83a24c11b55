//! Malformed batches are rejected by field name before any parameter changes.

use crate::common::{collect_rollout, small_ppo_config, SMALL_DIMS};
use hover_learner::{
    DaggerConfig, DaggerDims, DaggerLearner, DeviceChoice, DistillationBatch, LearnerError, PpoLearner,
};

#[test]
fn non_finite_or_mis_sized_rollouts_name_the_field() {
    let mut learner = PpoLearner::new(small_ppo_config(2), SMALL_DIMS).unwrap();
    let batch = collect_rollout(&mut learner, 2, 8, 1);
    let before = learner.parameters_by_name().unwrap();

    let mut nan_reward = batch.clone();
    nan_reward.rewards[3] = f32::NAN;
    let mut short_observations = batch.clone();
    short_observations.observations.pop();
    let mut zero_std = batch.clone();
    zero_std.action_stds[0] = 0.0;
    let mut missing_flags = batch.clone();
    missing_flags.truncated.clear();
    for (broken, field) in [
        (nan_reward, "rewards"),
        (short_observations, "observations"),
        (zero_std, "action_stds"),
        (missing_flags, "truncated"),
    ] {
        match learner.update(&broken) {
            Err(LearnerError::Batch { field: found, .. }) => assert_eq!(found, field),
            other => panic!("{field}: {other:?}"),
        }
    }
    assert_eq!(learner.parameters_by_name().unwrap(), before);
    assert_eq!(learner.iteration(), 0);
    learner.update(&batch).unwrap();
}

#[test]
fn distillation_batch_with_wrong_label_width_is_rejected() {
    let config = DaggerConfig {
        device: DeviceChoice::Cpu,
        hidden: vec![8],
        ..DaggerConfig::default()
    };
    let mut learner = DaggerLearner::new(
        config,
        DaggerDims {
            observations: 3,
            actions: 2,
        },
    )
    .unwrap();
    let batch = DistillationBatch {
        samples: 4,
        observations: vec![0.0; 12],
        oracle_actions: vec![0.0; 12],
    };
    assert!(matches!(
        learner.update(&batch),
        Err(LearnerError::Batch {
            field: "oracle_actions",
            ..
        })
    ));
}
