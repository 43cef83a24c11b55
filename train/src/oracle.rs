//! The oracle phase: PPO on the teacher observation, rolled out in the vectorised environment; with
//! `oracle.observation = "student"` the same loop trains the RL baselines (see [`hover_config::oracle`]).

use std::path::Path;
use std::time::Instant;

use hover_actor::env::{CurriculaState, VecEnv};
use hover_core::reward::{RewardGroup, RewardTerm, NUM_REWARD_TERMS};
use hover_core::robot::RobotModel;
use hover_learner::{Checkpoint, PpoDims, PpoLearner, PpoStats, RolloutBatch};

use crate::log::{EpisodeSummary, ProgressLog};
use crate::role::LEARNER_MANIFEST_FILE;
use crate::{load_motions, save_phase, RunConfig, TrainError};
use hover_config::PolicyObservation;

/// What one oracle iteration reports.
#[derive(Clone, Debug)]
pub struct OracleIteration {
    pub iteration: u64,
    pub stats: PpoStats,
    pub episodes: EpisodeSummary,
    /// Mean per-step sum of the task (tracking) reward terms.
    pub mean_tracking_reward: f64,
    pub mean_step_reward: f64,
    /// Mean per-step weighted value of each reward term, by [`RewardTerm::index`].
    pub mean_terms: [f64; NUM_REWARD_TERMS],
    /// Environments reset because of a non-finite value, since the start.
    pub non_finite_resets: u64,
    /// Where the penalty and randomisation curricula stand after the iteration.
    pub curricula: CurriculaState,
    /// Environment steps per second over the iteration (collection and update).
    pub fps: f64,
    pub elapsed_s: f64,
}

const COLUMNS: [&str; 13] = [
    "iteration",
    "Train/mean_reward",
    "Train/mean_episode_length",
    "Train/survival",
    "Train/mean_step_reward",
    "Train/mean_tracking_reward",
    "Loss/value_function",
    "Loss/surrogate",
    "Loss/entropy",
    "Policy/mean_kl",
    "Loss/learning_rate",
    "Policy/mean_noise_std",
    "Perf/total_fps",
];

/// The oracle checkpoint an earlier run left in `dir`, to distil again: a `hover-train` run's `oracle/`,
/// or an oracle checkpoint of a distributed run's store (`checkpoints/<id>/`, pulled or in place).
pub fn load_oracle(dir: &Path) -> Result<PpoLearner, TrainError> {
    let checkpoint = if dir.join(LEARNER_MANIFEST_FILE).is_file() {
        Checkpoint::read_with_manifest(dir, LEARNER_MANIFEST_FILE)?
    } else {
        Checkpoint::read_from_dir(dir)?
    };
    Ok(PpoLearner::from_checkpoint(&checkpoint)?)
}

/// Trains the oracle for the configured iterations or minutes; writes `oracle_progress.csv`, its
/// TensorBoard events (`tb/oracle/`) and the final checkpoint (`oracle/`) under `out`, calling `report` after every iteration.
pub fn train_oracle(
    config: &RunConfig,
    out: &Path,
    mut report: impl FnMut(&OracleIteration),
) -> Result<PpoLearner, TrainError> {
    let model = RobotModel::h1();
    let motions = load_motions(&config.motions, &model)?;
    let mut env_config = config.env.clone();
    let observation = config.oracle.observation;
    observation.configure(&mut env_config);
    let mut env = VecEnv::new(&model, &env_config, motions)?;
    let dims = PpoDims {
        observations: observation.width(&env),
        critic_observations: env.teacher_layout().critic.len(),
        actions: env.num_actions(),
    };
    let mut learner = PpoLearner::new(config.ppo.clone(), dims)?;
    std::fs::create_dir_all(out).map_err(|source| TrainError::Io {
        path: out.to_path_buf(),
        source,
    })?;
    let term_columns: Vec<String> = RewardTerm::ALL
        .iter()
        .map(|t| format!("Episode_Reward/{}", t.name()))
        .collect();
    let columns: Vec<&str> = COLUMNS
        .iter()
        .copied()
        .chain(term_columns.iter().map(String::as_str))
        .chain([
            "Env/non_finite_resets",
            "Curriculum/penalty_scale",
            "Curriculum/randomization_strength",
        ])
        .collect();
    let mut progress = ProgressLog::create(out, "oracle", &columns)?;
    let task_terms: Vec<usize> = RewardTerm::ALL
        .iter()
        .filter(|t| t.group() == RewardGroup::Task)
        .map(|t| t.index())
        .collect();

    let started = Instant::now();
    let schedule = &config.schedule;
    for iteration in 0..schedule.oracle_iterations {
        if started.elapsed().as_secs_f64() > schedule.oracle_minutes * 60.0 {
            break;
        }
        let iteration_started = Instant::now();
        let rollout = collect(&mut env, &mut learner, observation, schedule.steps_per_env, &task_terms)?;
        let stats = learner.update(&rollout.batch)?;
        let samples = rollout.batch.samples() as f64;
        let record = OracleIteration {
            iteration,
            stats,
            episodes: EpisodeSummary::of(&rollout.episodes),
            mean_tracking_reward: rollout.tracking_reward / samples,
            mean_step_reward: rollout.batch.rewards.iter().map(|r| f64::from(*r)).sum::<f64>() / samples,
            mean_terms: rollout.term_sums.map(|t| t / samples),
            non_finite_resets: env.non_finite_resets(),
            curricula: env.curricula_state(),
            fps: samples / iteration_started.elapsed().as_secs_f64(),
            elapsed_s: started.elapsed().as_secs_f64(),
        };
        let s = &record.stats;
        let mut row = vec![
            iteration as f64,
            record.episodes.mean_return,
            record.episodes.mean_length,
            record.episodes.survival,
            record.mean_step_reward,
            record.mean_tracking_reward,
            s.mean_value_loss,
            s.mean_surrogate_loss,
            s.mean_entropy,
            s.mean_kl,
            s.learning_rate,
            s.mean_noise_std,
            record.fps,
        ];
        row.extend(record.mean_terms);
        row.push(record.non_finite_resets as f64);
        row.push(record.curricula.penalty_scale);
        row.push(record.curricula.randomization_strength);
        progress.row(&row)?;
        report(&record);
        if schedule.checkpoint_interval > 0 && (iteration + 1) % schedule.checkpoint_interval == 0 {
            save_phase(
                &out.join("oracle"),
                &learner.checkpoint()?,
                &learner.export_acting_policy()?,
            )?;
        }
    }
    save_phase(
        &out.join("oracle"),
        &learner.checkpoint()?,
        &learner.export_acting_policy()?,
    )?;
    Ok(learner)
}

struct Rollout {
    batch: RolloutBatch,
    episodes: Vec<hover_actor::env::EpisodeStats>,
    tracking_reward: f64,
    term_sums: [f64; NUM_REWARD_TERMS],
}

/// Steps every environment `steps` times with the learner's stochastic policy on `observation`.
fn collect(
    env: &mut VecEnv,
    learner: &mut PpoLearner,
    observation: PolicyObservation,
    steps: usize,
    task_terms: &[usize],
) -> Result<Rollout, TrainError> {
    let n = env.num_envs();
    let mut batch = RolloutBatch {
        steps,
        envs: n,
        ..RolloutBatch::default()
    };
    let mut episodes = Vec::new();
    let mut tracking_reward = 0.0;
    let mut term_sums = [0.0; NUM_REWARD_TERMS];
    for _ in 0..steps {
        let (observations, critic) = (observation.of(env.buffers()).to_vec(), env.buffers().critic.clone());
        let sample = learner.act(&observations, &critic, n)?;
        let out = env.step(&sample.actions)?;
        let final_values = if out.truncated.iter().any(|&t| t) {
            learner.values(&out.final_critic, n)?
        } else {
            vec![0.0; n]
        };
        for row in out.reward_terms.chunks(NUM_REWARD_TERMS) {
            tracking_reward += task_terms.iter().map(|&t| f64::from(row[t])).sum::<f64>();
            for (sum, v) in term_sums.iter_mut().zip(row) {
                *sum += f64::from(*v);
            }
        }
        batch.observations.extend_from_slice(&observations);
        batch.critic_observations.extend_from_slice(&critic);
        batch.actions.extend_from_slice(&sample.actions);
        batch.log_probs.extend_from_slice(&sample.log_probs);
        batch.action_means.extend_from_slice(&sample.action_means);
        batch.action_stds.extend_from_slice(&sample.action_stds);
        batch.values.extend_from_slice(&sample.values);
        batch.rewards.extend_from_slice(&out.rewards);
        batch.terminated.extend_from_slice(&out.terminated);
        batch.truncated.extend_from_slice(&out.truncated);
        batch.final_values.extend_from_slice(&final_values);
        episodes.extend(out.finished.iter().map(|(_, s)| s.clone()));
    }
    batch.last_values = learner.values(&env.buffers().critic, n)?;
    Ok(Rollout {
        batch,
        episodes,
        tracking_reward,
        term_sums,
    })
}

#[cfg(test)]
mod tests {
    use hover_learner::{PpoConfig, PpoDims};

    use super::*;

    fn tiny_oracle() -> PpoLearner {
        let config = PpoConfig {
            actor_hidden: vec![8],
            critic_hidden: vec![8],
            ..PpoConfig::default()
        };
        let dims = PpoDims {
            observations: 5,
            critic_observations: 6,
            actions: 3,
        };
        PpoLearner::new(config, dims).unwrap()
    }

    #[test]
    fn regression_an_oracle_checkpoint_of_a_distributed_runs_store_loads_for_distillation() {
        let oracle = tiny_oracle();
        let checkpoint = oracle.checkpoint().unwrap();
        let dir = tempfile::tempdir().unwrap();
        // A store checkpoint: the learner's manifest under its own name, beside the store's manifest.
        std::fs::write(
            dir.path().join(LEARNER_MANIFEST_FILE),
            serde_json::to_vec(&checkpoint.manifest).unwrap(),
        )
        .unwrap();
        std::fs::write(dir.path().join(crate::role::LEARNER_TENSORS_FILE), &checkpoint.tensors).unwrap();
        std::fs::write(dir.path().join("manifest.json"), br#"{"id": "000020-oracle-00000988"}"#).unwrap();
        let loaded = load_oracle(dir.path()).unwrap();
        assert_eq!(loaded.checkpoint().unwrap(), checkpoint);

        // A hover-train run's oracle/.
        let run = tempfile::tempdir().unwrap();
        checkpoint.write_to_dir(run.path()).unwrap();
        assert_eq!(load_oracle(run.path()).unwrap().checkpoint().unwrap(), checkpoint);
    }
}
