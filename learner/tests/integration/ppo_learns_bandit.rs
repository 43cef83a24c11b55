//! Learning sanity without the robot: PPO learns a continuous bandit whose best action equals the
//! observation (reward −‖a − o‖², one-step episodes).

use hover_learner::{DeviceChoice, PpoConfig, PpoDims, PpoLearner, RolloutBatch};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const WIDTH: usize = 2;

fn mean_squared_error_of_mean_action(learner: &PpoLearner, observations: &[f32]) -> f32 {
    let means = learner.mean_actions(observations, observations.len() / WIDTH).unwrap();
    means
        .iter()
        .zip(observations)
        .map(|(m, o)| (m - o).powi(2))
        .sum::<f32>()
        / (observations.len() / WIDTH) as f32
}

#[test]
fn ppo_learns_action_equals_observation() {
    let dims = PpoDims {
        observations: WIDTH,
        critic_observations: WIDTH,
        actions: WIDTH,
    };
    let config = PpoConfig {
        seed: 1,
        device: DeviceChoice::Cpu,
        actor_hidden: vec![32, 32],
        critic_hidden: vec![32, 32],
        ..PpoConfig::default()
    };
    let mut learner = PpoLearner::new(config, dims).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let probe: Vec<f32> = (0..256 * WIDTH).map(|_| rng.random_range(-1.0f32..1.0)).collect();
    let initial_error = mean_squared_error_of_mean_action(&learner, &probe);

    let (steps, envs) = (4, 256);
    let mut first_reward = None;
    let mut last_reward = 0.0;
    for _ in 0..ITERATIONS {
        let mut batch = RolloutBatch {
            steps,
            envs,
            ..RolloutBatch::default()
        };
        for _ in 0..steps {
            let observations: Vec<f32> = (0..envs * WIDTH).map(|_| rng.random_range(-1.0f32..1.0)).collect();
            let sample = learner.act(&observations, &observations, envs).unwrap();
            let rewards: Vec<f32> = sample
                .actions
                .chunks_exact(WIDTH)
                .zip(observations.chunks_exact(WIDTH))
                .map(|(a, o)| -a.iter().zip(o).map(|(x, y)| (x - y).powi(2)).sum::<f32>())
                .collect();
            batch.observations.extend_from_slice(&observations);
            batch.critic_observations.extend_from_slice(&observations);
            batch.actions.extend(sample.actions);
            batch.log_probs.extend(sample.log_probs);
            batch.action_means.extend(sample.action_means);
            batch.action_stds.extend(sample.action_stds);
            batch.values.extend(sample.values);
            batch.rewards.extend(rewards);
            batch.terminated.extend(std::iter::repeat_n(true, envs));
            batch.truncated.extend(std::iter::repeat_n(false, envs));
            batch.final_values.extend(std::iter::repeat_n(0.0, envs));
        }
        batch.last_values = vec![0.0; envs];
        let mean_reward = batch.rewards.iter().sum::<f32>() / batch.rewards.len() as f32;
        first_reward.get_or_insert(mean_reward);
        last_reward = mean_reward;
        learner.update(&batch).unwrap();
    }
    let final_error = mean_squared_error_of_mean_action(&learner, &probe);
    let first_reward = first_reward.unwrap();
    eprintln!("mean-action error {initial_error:.4} → {final_error:.4}, reward {first_reward:.3} → {last_reward:.3}");
    assert!(final_error < 0.05, "mean action error {initial_error} → {final_error}");
    assert!(final_error < initial_error / 5.0);
    assert!(
        last_reward > first_reward + 0.5,
        "reward {first_reward} → {last_reward}"
    );
}

/// 20 × 1024 samples: the mean-action error falls from ~0.9 to ~0.003 (measured with seed 1).
const ITERATIONS: usize = 20;
