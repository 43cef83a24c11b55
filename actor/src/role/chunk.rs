//! A rollout of T steps of the actor's environments, and its encoding as trajectory chunks (one per
//! range of environments, each small enough for the message size limit).

use hover_core::reward::RewardTerm;
use hover_proto::tensor::TensorError;
use hover_proto::{EpisodeStats as WireEpisode, Tensor, TrajectoryChunk};

use crate::env::{EpisodeStats, StepBuffers};

/// One policy step of all N environments.
#[derive(Clone, Debug, Default)]
pub struct RolloutStep {
    /// The observations the actions were chosen on, by layout name, `[N, size]` each.
    pub observations: Vec<(String, Vec<f32>)>,
    /// `[N, A]`.
    pub actions: Vec<f32>,
    /// `[N]`, `[N, A]`, `[N, A]`: present for a stochastic (PPO) policy.
    pub log_probs: Option<Vec<f32>>,
    pub action_means: Option<Vec<f32>>,
    pub action_stds: Option<Vec<f32>>,
    pub rewards: Vec<f32>,
    pub terminated: Vec<bool>,
    pub truncated: Vec<bool>,
    /// Critic observations of the states truncated episodes ended in, `[N, size]` (when the phase has a
    /// critic).
    pub final_critic: Option<Vec<f32>>,
    pub finished: Vec<(usize, EpisodeStats)>,
}

impl RolloutStep {
    /// The step's outputs from the environment, after acting on `observations`.
    pub fn record(observations: Vec<(String, Vec<f32>)>, actions: Vec<f32>, out: &StepBuffers, critic: bool) -> Self {
        RolloutStep {
            observations,
            actions,
            rewards: out.rewards.clone(),
            terminated: out.terminated.clone(),
            truncated: out.truncated.clone(),
            final_critic: critic.then(|| out.final_critic.clone()),
            finished: out.finished.clone(),
            ..RolloutStep::default()
        }
    }
}

/// T steps of N environments, and the observations after the last step.
#[derive(Clone, Debug, Default)]
pub struct Rollout {
    pub envs: usize,
    pub action_size: usize,
    /// Width of each observation layout, by name.
    pub widths: Vec<(String, usize)>,
    pub steps: Vec<RolloutStep>,
    pub bootstrap: Vec<(String, Vec<f32>)>,
    /// Where the environment stood after the last step, by curve column name (every chunk carries them).
    pub env_gauges: Vec<(String, f64)>,
}

/// Identity of the chunks of one rollout.
#[derive(Clone, Debug, Default)]
pub struct ChunkTag {
    pub actor_id: String,
    pub policy_version: u64,
    pub epoch: u64,
}

impl Rollout {
    /// f32 values one step of one environment contributes to a chunk, at most (observations, actions,
    /// distribution, reward, and a final critic observation), and those of the bootstrap observations.
    pub fn floats_per_env(&self) -> (usize, usize) {
        let observations: usize = self.widths.iter().map(|(_, w)| w).sum();
        let critic = self.width("critic").unwrap_or(0);
        (observations + critic + 3 * self.action_size + 2, observations)
    }

    fn width(&self, name: &str) -> Option<usize> {
        self.widths.iter().find(|(n, _)| n == name).map(|(_, w)| *w)
    }
}

/// Encodes `rollout` into chunks of at most `max_envs` environments each (sequence numbers left at 0 for
/// the sender to assign).
pub fn encode_rollout(rollout: &Rollout, tag: &ChunkTag, max_envs: usize) -> Result<Vec<TrajectoryChunk>, TensorError> {
    let max_envs = max_envs.max(1);
    (0..rollout.envs)
        .step_by(max_envs)
        .map(|start| encode_range(rollout, tag, start, (start + max_envs).min(rollout.envs)))
        .collect()
}

fn encode_range(rollout: &Rollout, tag: &ChunkTag, start: usize, end: usize) -> Result<TrajectoryChunk, TensorError> {
    let steps = rollout.steps.len();
    let n = end - start;
    let a = rollout.action_size;
    let shape3 = |w: usize| [steps as u32, n as u32, w as u32];
    let gather = |w: usize, pick: &dyn Fn(&RolloutStep) -> &[f32]| -> Vec<f32> {
        rollout
            .steps
            .iter()
            .flat_map(|s| pick(s)[start * w..end * w].iter().copied())
            .collect()
    };
    let mut observations = Vec::new();
    for (index, (name, width)) in rollout.widths.iter().enumerate() {
        let values = gather(*width, &|s| s.observations[index].1.as_slice());
        observations.push(Tensor::from_f32(name.clone(), &shape3(*width), &values)?);
    }
    let mut bootstrap = Vec::new();
    for ((name, width), (_, values)) in rollout.widths.iter().zip(&rollout.bootstrap) {
        let rows = &values[start * width..end * width];
        bootstrap.push(Tensor::from_f32(name.clone(), &[n as u32, *width as u32], rows)?);
    }
    let flags = |pick: &dyn Fn(&RolloutStep) -> &[bool]| -> Vec<u8> {
        rollout
            .steps
            .iter()
            .flat_map(|s| pick(s)[start..end].iter().map(|f| u8::from(*f)))
            .collect()
    };
    let optional = |pick: &dyn Fn(&RolloutStep) -> Option<&[f32]>, w: usize, name: &str, shape: &[u32]| {
        if rollout.steps.iter().all(|s| pick(s).is_some()) {
            let values = gather(w, &|s| pick(s).unwrap_or_default());
            Tensor::from_f32(name, shape, &values).map(Some)
        } else {
            Ok(None)
        }
    };
    let per_step = [steps as u32, n as u32];
    let mut chunk = TrajectoryChunk {
        actor_id: tag.actor_id.clone(),
        policy_version: tag.policy_version,
        epoch: tag.epoch,
        steps: steps as u32,
        envs: n as u32,
        env_offset: start as u32,
        observations,
        bootstrap_observations: bootstrap,
        actions: Some(Tensor::from_f32("actions", &shape3(a), &gather(a, &|s| &s.actions))?),
        log_probs: optional(&|s| s.log_probs.as_deref(), 1, "log_probs", &per_step)?,
        action_means: optional(&|s| s.action_means.as_deref(), a, "action_means", &shape3(a))?,
        action_stds: optional(&|s| s.action_stds.as_deref(), a, "action_stds", &shape3(a))?,
        rewards: Some(Tensor::from_f32("rewards", &per_step, &gather(1, &|s| &s.rewards))?),
        terminated: flags(&|s| &s.terminated).into(),
        truncated: flags(&|s| &s.truncated).into(),
        episodes: episodes(rollout, start, end),
        env_gauges: rollout.env_gauges.iter().cloned().collect(),
        ..TrajectoryChunk::default()
    };
    if let Some(width) = rollout.width("critic") {
        let mut finals = Vec::new();
        for step in &rollout.steps {
            if let Some(final_critic) = &step.final_critic {
                for env in (start..end).filter(|&e| step.truncated[e]) {
                    finals.extend_from_slice(&final_critic[env * width..(env + 1) * width]);
                }
            }
        }
        let rows = (finals.len() / width.max(1)) as u32;
        chunk.final_observations = vec![Tensor::from_f32("critic", &[rows, width as u32], &finals)?];
    }
    Ok(chunk)
}

fn episodes(rollout: &Rollout, start: usize, end: usize) -> Vec<WireEpisode> {
    rollout
        .steps
        .iter()
        .flat_map(|s| s.finished.iter())
        .filter(|(env, _)| (start..end).contains(env))
        .map(|(env, stats)| WireEpisode {
            env_index: (env - start) as u32,
            length: stats.length,
            total_reward: stats.episode_return as f32,
            survived: stats.survived(),
            reward_terms: RewardTerm::ALL
                .iter()
                .map(|t| (t.name().to_string(), stats.term_sums[t.index()] as f32))
                .collect(),
        })
        .collect()
}
