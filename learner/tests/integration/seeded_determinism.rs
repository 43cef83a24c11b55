//! Equal seeds give bit-identical updates; different seeds give different ones.

use crate::common::{collect_rollout, small_ppo_config, SMALL_DIMS};
use hover_learner::{DaggerConfig, DaggerDims, DaggerLearner, DeviceChoice, DistillationBatch, PpoLearner, PpoStats};

fn ppo_run(seed: u64) -> (Vec<PpoStats>, Vec<(String, Vec<f32>)>) {
    let mut learner = PpoLearner::new(small_ppo_config(seed), SMALL_DIMS).unwrap();
    let mut stats = Vec::new();
    for iteration in 0..2 {
        let batch = collect_rollout(&mut learner, 4, 16, 100 + iteration);
        stats.push(learner.update(&batch).unwrap());
    }
    (stats, learner.parameters_by_name().unwrap())
}

#[test]
fn equal_seeds_give_equal_ppo_updates() {
    let (stats_a, params_a) = ppo_run(7);
    let (stats_b, params_b) = ppo_run(7);
    assert_eq!(stats_a, stats_b);
    assert_eq!(params_a, params_b);
}

#[test]
fn different_seeds_give_different_ppo_updates() {
    let (stats_a, params_a) = ppo_run(7);
    let (stats_b, params_b) = ppo_run(8);
    assert_ne!(stats_a, stats_b);
    assert_ne!(params_a, params_b);
}

fn dagger_run(seed: u64) -> (f64, Vec<(String, Vec<f32>)>) {
    let config = DaggerConfig {
        seed,
        device: DeviceChoice::Cpu,
        hidden: vec![16, 16],
        ..DaggerConfig::default()
    };
    let mut learner = DaggerLearner::new(
        config,
        DaggerDims {
            observations: 5,
            actions: 2,
        },
    )
    .unwrap();
    let observations: Vec<f32> = (0..64 * 5).map(|i| ((i * 37 % 17) as f32) / 17.0 - 0.5).collect();
    let oracle_actions: Vec<f32> = (0..64 * 2).map(|i| ((i * 11 % 7) as f32) / 7.0).collect();
    let stats = learner
        .update(&DistillationBatch {
            samples: 64,
            observations,
            oracle_actions,
        })
        .unwrap();
    (stats.mean_loss, learner.parameters_by_name().unwrap())
}

#[test]
fn equal_seeds_give_equal_dagger_updates_and_different_seeds_differ() {
    let (loss_a, params_a) = dagger_run(3);
    let (loss_b, params_b) = dagger_run(3);
    let (loss_c, params_c) = dagger_run(4);
    assert_eq!((loss_a, &params_a), (loss_b, &params_b));
    assert_ne!(loss_a, loss_c);
    assert_ne!(params_a, params_c);
}
