//! A training phase's rollouts, apart from where they go: the environment the phase's policy acts in, and
//! T steps of it under a policy. The actor process streams them to the learner; `hover-train` hands them
//! to the same learner loop in-process.

use std::sync::Arc;
use std::time::Instant;

use hover_core::motion::MotionLibrary;
use hover_core::policy::MlpPolicy;
use hover_core::robot::RobotModel;

use super::chunk::{Rollout, RolloutStep};
use super::config::phase_observations;
use super::gaussian::GaussianSampler;
use super::ActorError;
use crate::env::{CurriculaState, EnvConfig, VecEnv};

/// Which network a training phase trains, and so acts with.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PhaseNetwork {
    /// PPO's policy: the oracle, or an RL baseline on the student observation.
    Oracle,
    /// DAgger's student.
    Student,
}

impl PhaseNetwork {
    /// The name policies of this network are published under.
    pub fn name(self) -> &'static str {
        match self {
            PhaseNetwork::Oracle => "oracle",
            PhaseNetwork::Student => "student",
        }
    }

    /// The observation layout the network's policy reads, among the phase's `observations`: the teacher
    /// observation for an oracle, the student's for a student or a baseline (a PPO phase without one).
    pub fn policy_input(self, observations: &[String]) -> &'static str {
        let has_teacher = observations.iter().any(|name| name == "teacher");
        if self == PhaseNetwork::Oracle && has_teacher {
            "teacher"
        } else {
            "student"
        }
    }
}

/// The environment of a phase: the run's, writing exactly `observations`. A policy on the student
/// observation acts around the default pose and its episodes end on the distance of the keypoints it is
/// commanded, in distillation and in the RL baselines alike.
pub fn phase_env_config(
    env: &EnvConfig,
    network: PhaseNetwork,
    observations: &[String],
    seed_offset: u64,
) -> Result<EnvConfig, ActorError> {
    let mut config = env.clone();
    if network.policy_input(observations) == "student" {
        config = config.for_student_policy();
        config.track_masked_keypoints_only = true;
    }
    config.observations = phase_observations(observations)?;
    config.seed = config.seed.wrapping_add(seed_offset);
    Ok(config)
}

/// A per-actor seed offset, so that actors of one run do not repeat each other's episodes.
pub fn seed_of(id: &str) -> u64 {
    id.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x100_0000_01b3)
    })
}

/// The environments of one training phase and the sampler of its stochastic actions.
pub struct PhaseRollouts {
    env: VecEnv,
    sampler: GaussianSampler,
    network: PhaseNetwork,
    observations: Vec<String>,
}

impl PhaseRollouts {
    /// The phase's environments for the producer `id` (its seed offset).
    pub fn new(
        model: &RobotModel,
        env: &EnvConfig,
        motions: Arc<MotionLibrary>,
        network: PhaseNetwork,
        observations: &[String],
        id: &str,
    ) -> Result<PhaseRollouts, ActorError> {
        let config = phase_env_config(env, network, observations, seed_of(id))?;
        Ok(PhaseRollouts {
            env: VecEnv::new(model, &config, motions)?,
            sampler: GaussianSampler::new(config.seed ^ 0x5eed),
            network,
            observations: observations.to_vec(),
        })
    }

    pub fn num_envs(&self) -> usize {
        self.env.num_envs()
    }

    pub fn curricula_state(&self) -> CurriculaState {
        self.env.curricula_state()
    }

    pub fn restore_curricula(&mut self, state: &CurriculaState) {
        self.env.restore_curricula(state);
    }

    /// Steps every environment `steps` times with `policy` (sampling from it when it has a `log_std`);
    /// returns the rollout and the seconds spent inside the environment.
    pub fn roll_out(&mut self, policy: &MlpPolicy, steps: usize) -> Result<(Rollout, f64), ActorError> {
        let env = &mut self.env;
        let names = &self.observations;
        let n = env.num_envs();
        let input = self.network.policy_input(names);
        let observations_of = |env: &VecEnv| -> Vec<(String, Vec<f32>)> {
            names
                .iter()
                .map(|name| {
                    let b = env.buffers();
                    let values = match name.as_str() {
                        "teacher" => &b.teacher,
                        "critic" => &b.critic,
                        "reference_action" => &b.reference_action,
                        _ => &b.student,
                    };
                    (name.clone(), values.clone())
                })
                .collect()
        };
        let widths: Vec<(String, usize)> = observations_of(env)
            .into_iter()
            .map(|(name, values)| (name, values.len() / n))
            .collect();
        if !widths.iter().any(|(name, _)| name == input) {
            return Err(ActorError::Protocol(format!(
                "the {} policy reads {input:?}, which this phase does not provide",
                self.network.name()
            )));
        }
        let mut rollout = Rollout {
            envs: n,
            action_size: env.num_actions(),
            widths,
            ..Rollout::default()
        };
        let critic = names.iter().any(|name| name == "critic");
        let mut env_seconds = 0.0;
        for _ in 0..steps {
            let observations = observations_of(env);
            let policy_obs = &observations
                .iter()
                .find(|(name, _)| name == input)
                .expect("checked above")
                .1;
            let means = policy.forward(policy_obs, n)?;
            let (actions, distribution) = match policy.log_std() {
                Some(log_std) => {
                    let (actions, log_probs) = self.sampler.sample(&means, log_std);
                    let stds: Vec<f32> = (0..n).flat_map(|_| log_std.iter().map(|s| s.exp())).collect();
                    (actions, Some((log_probs, means, stds)))
                }
                None => (means, None),
            };
            let started = Instant::now();
            let out = env.step(&actions)?;
            env_seconds += started.elapsed().as_secs_f64();
            let mut step = RolloutStep::record(observations, actions, out, critic);
            if let Some((log_probs, means, stds)) = distribution {
                step.log_probs = Some(log_probs);
                step.action_means = Some(means);
                step.action_stds = Some(stds);
            }
            rollout.steps.push(step);
        }
        rollout.bootstrap = observations_of(env);
        let curricula = env.curricula_state();
        rollout.env_gauges = vec![
            ("Env/non_finite_resets".into(), env.non_finite_resets() as f64),
            ("Curriculum/penalty_scale".into(), curricula.penalty_scale),
            (
                "Curriculum/randomization_strength".into(),
                curricula.randomization_strength,
            ),
        ];
        Ok((rollout, env_seconds))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::ActionTargets;

    fn names(list: &[&str]) -> Vec<String> {
        list.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn a_ppo_phase_without_the_teacher_observation_acts_as_a_student() {
        let oracle = names(&["teacher", "critic"]);
        let baseline = names(&["student", "critic"]);
        let distill = names(&["teacher", "student", "reference_action"]);
        assert_eq!(PhaseNetwork::Oracle.policy_input(&oracle), "teacher");
        assert_eq!(PhaseNetwork::Oracle.policy_input(&baseline), "student");
        assert_eq!(PhaseNetwork::Student.policy_input(&distill), "student");

        let env = EnvConfig {
            action: ActionTargets::Reference,
            ..EnvConfig::default()
        };
        let as_oracle = phase_env_config(&env, PhaseNetwork::Oracle, &oracle, 0).unwrap();
        assert!(!as_oracle.track_masked_keypoints_only);
        assert_eq!(as_oracle.action, ActionTargets::Reference);
        for (network, observations) in [(PhaseNetwork::Oracle, &baseline), (PhaseNetwork::Student, &distill)] {
            let config = phase_env_config(&env, network, observations, 7).unwrap();
            assert!(config.track_masked_keypoints_only, "{network:?}");
            assert_eq!(config.action, ActionTargets::DefaultPose, "{network:?}");
            assert_eq!(config.seed, env.seed.wrapping_add(7));
        }
    }
}
