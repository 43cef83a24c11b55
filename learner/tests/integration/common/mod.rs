//! Helpers shared by the learner's integration tests.
#![allow(dead_code)]

use hover_learner::{DeviceChoice, PpoConfig, PpoDims, PpoLearner, RolloutBatch};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Small widths for algorithm tests.
pub const SMALL_DIMS: PpoDims = PpoDims {
    observations: 6,
    critic_observations: 8,
    actions: 3,
};

/// A CPU PPO config with small networks.
pub fn small_ppo_config(seed: u64) -> PpoConfig {
    PpoConfig {
        seed,
        device: DeviceChoice::Cpu,
        actor_hidden: vec![16, 16],
        critic_hidden: vec![16, 16],
        ..PpoConfig::default()
    }
}

/// Uniform values in [low, high).
pub fn uniform(rng: &mut ChaCha8Rng, len: usize, low: f32, high: f32) -> Vec<f32> {
    (0..len).map(|_| rng.random_range(low..high)).collect()
}

/// A rollout collected by the learner's own `act` in a synthetic environment: random observations,
/// reward −‖a‖², episodes that terminate or time out at random.
pub fn collect_rollout(learner: &mut PpoLearner, steps: usize, envs: usize, seed: u64) -> RolloutBatch {
    let dims = *learner.dims();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut batch = RolloutBatch {
        steps,
        envs,
        ..RolloutBatch::default()
    };
    for _ in 0..steps {
        let observations = uniform(&mut rng, envs * dims.observations, -2.0, 3.0);
        let critic_observations = uniform(&mut rng, envs * dims.critic_observations, -1.0, 1.0);
        let sample = learner.act(&observations, &critic_observations, envs).expect("act");
        let rewards: Vec<f32> = sample
            .actions
            .chunks_exact(dims.actions)
            .map(|a| -a.iter().map(|x| x * x).sum::<f32>())
            .collect();
        let terminated: Vec<bool> = (0..envs).map(|_| rng.random_bool(0.1)).collect();
        let truncated: Vec<bool> = (0..envs).map(|_| rng.random_bool(0.1)).collect();
        let final_critic = uniform(&mut rng, envs * dims.critic_observations, -1.0, 1.0);
        let final_values = learner.values(&final_critic, envs).expect("values");
        batch.observations.extend(observations);
        batch.critic_observations.extend(critic_observations);
        batch.actions.extend(sample.actions);
        batch.log_probs.extend(sample.log_probs);
        batch.action_means.extend(sample.action_means);
        batch.action_stds.extend(sample.action_stds);
        batch.values.extend(sample.values);
        batch.rewards.extend(rewards);
        batch.terminated.extend(terminated);
        batch.truncated.extend(truncated);
        batch.final_values.extend(final_values);
    }
    let last_critic = uniform(&mut rng, envs * dims.critic_observations, -1.0, 1.0);
    batch.last_values = learner.values(&last_critic, envs).expect("values");
    batch
}

/// A fresh, empty temporary directory unique to this process and `name`.
pub fn temporary_dir(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("hover-learner-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("create temporary dir");
    dir
}
