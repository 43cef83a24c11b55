//! A phase in one process (`hover-train`): rollouts from an in-process vectorised environment, stepped by
//! the actor's own rollout code with the acting policy as the actors run it, one rollout per update
//! (on-policy, nothing dropped); checkpoints in a directory of the run; the phase ends at its target
//! iterations or minutes.

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use hover_actor::env::EnvConfig;
use hover_actor::role::{encode_rollout, ChunkTag, PhaseNetwork, PhaseRollouts};
use hover_core::motion::MotionLibrary;
use hover_core::policy::MlpPolicy;
use hover_core::robot::RobotModel;
use hover_learner::Checkpoint;
use hover_proto::TrajectoryChunk;

use super::{Gathered, IterationRecord, PhaseEnd, PhaseHost};
use crate::{save_phase, TrainError};

/// The producer id of in-process rollouts: the id the coordinator gives the first actor that registers,
/// so that a distributed run with one actor seeds its environments alike.
pub const LOCAL_ACTOR_ID: &str = "actor-1";

pub struct LocalHost {
    rollouts: PhaseRollouts,
    policy: Option<(u64, MlpPolicy)>,
    steps_per_env: usize,
    /// Where the phase's checkpoint is kept (`oracle/`, `student/`).
    dir: PathBuf,
    target_iterations: u64,
    minutes: f64,
    started: Instant,
}

/// What a local phase runs on and for how long.
pub struct LocalPhase<'a> {
    pub model: &'a RobotModel,
    pub env: &'a EnvConfig,
    pub motions: Arc<MotionLibrary>,
    pub network: PhaseNetwork,
    /// The observation layouts the phase's learner needs.
    pub observations: &'a [String],
    pub steps_per_env: usize,
    pub dir: PathBuf,
    pub target_iterations: u64,
    pub minutes: f64,
}

impl LocalHost {
    pub fn new(phase: LocalPhase<'_>) -> Result<LocalHost, TrainError> {
        Ok(LocalHost {
            rollouts: PhaseRollouts::new(
                phase.model,
                phase.env,
                phase.motions,
                phase.network,
                phase.observations,
                LOCAL_ACTOR_ID,
            )?,
            policy: None,
            steps_per_env: phase.steps_per_env,
            dir: phase.dir,
            target_iterations: phase.target_iterations,
            minutes: phase.minutes,
            started: Instant::now(),
        })
    }
}

impl PhaseHost for LocalHost {
    type Error = TrainError;

    fn publish(&mut self, iteration: u64, policy: Vec<u8>) -> Result<(), TrainError> {
        if self.policy.as_ref().is_none_or(|(held, _)| *held != iteration) {
            let parsed = MlpPolicy::from_safetensors(&policy).map_err(hover_actor::role::ActorError::from)?;
            self.policy = Some((iteration, parsed));
        }
        Ok(())
    }

    fn phase_end(&mut self, iteration: u64) -> PhaseEnd {
        if iteration >= self.target_iterations || self.started.elapsed().as_secs_f64() > self.minutes * 60.0 {
            PhaseEnd::Reached
        } else {
            PhaseEnd::Continue
        }
    }

    fn gather(&mut self, _samples: usize) -> Result<Option<Gathered>, TrainError> {
        let (version, policy) = self
            .policy
            .as_ref()
            .expect("a policy is published before the first gather");
        let (rollout, _) = self.rollouts.roll_out(policy, self.steps_per_env)?;
        let tag = ChunkTag {
            actor_id: LOCAL_ACTOR_ID.into(),
            policy_version: *version,
            epoch: 0,
        };
        let chunks: Vec<TrajectoryChunk> = encode_rollout(&rollout, &tag, rollout.envs).map_err(|e| {
            TrainError::Rollout(hover_actor::role::ActorError::Protocol(format!(
                "encoding a rollout: {e}"
            )))
        })?;
        Ok(Some(Gathered {
            chunks,
            policy_lag: 0.0,
            stale_chunks: 0,
        }))
    }

    fn save(&mut self, _iteration: u64, checkpoint: &Checkpoint, policy: Vec<u8>) -> Result<(), TrainError> {
        save_phase(&self.dir, checkpoint, &policy)
    }

    fn end_phase(&mut self, iteration: u64, checkpoint: &Checkpoint, policy: Vec<u8>) -> Result<(), TrainError> {
        self.save(iteration, checkpoint, policy)
    }

    fn after_update(&mut self, _record: &IterationRecord, _chunks: &[TrajectoryChunk]) {}
}
