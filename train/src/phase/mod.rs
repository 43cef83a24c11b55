//! The one training loop of a phase, in the spirit of rsl_rl's `OnPolicyRunner`: publish the acting
//! policy, end the phase when it is over (saving its phase-end checkpoint), else gather a batch of
//! trajectory chunks, update, write the curve's row and save a checkpoint on the schedule.
//!
//! `hover-train` and the learner process run this same loop; they differ only in their [`PhaseHost`]:
//! [`LocalHost`] rolls out an in-process vectorised environment with the actor's own rollout code and
//! keeps checkpoints in the run directory, the learner process's host takes the actors' chunks and
//! uploads checkpoints to the coordinator (`role::phases`). Every batch reaches the learner as
//! trajectory chunks either way.

mod curve;
mod local;
mod oracle;
pub(crate) mod student;

use std::path::Path;
use std::time::Instant;

use hover_actor::role::PhaseNetwork;
use hover_learner::Checkpoint;
use hover_proto::trajectory::TrajectoryRequirements;
use hover_proto::TrajectoryChunk;

pub use curve::{curve_columns, IterationRecord};
pub use local::{LocalHost, LocalPhase, LOCAL_ACTOR_ID};
pub use oracle::OracleLearner;
pub use student::StudentLearner;

use crate::log::ProgressLog;
use crate::{RunConfig, TrainError};

/// A learner that trains one phase on trajectory chunks.
pub trait PhaseLearner {
    /// The network it trains; its acting policy is published under this network's name.
    const NETWORK: PhaseNetwork;
    /// The curve's name: `<CURVE>_progress.csv` and `tb/<CURVE>/`.
    const CURVE: &'static str;
    /// The columns of this learner's own values, between the episode means and the throughput columns
    /// every curve has.
    const COLUMNS: &'static [&'static str];
    /// Whether an update needs rollouts of the policy it updates. DAgger's labels are recomputed on
    /// arrival, so its chunks of any earlier version of this learner serve.
    const ON_POLICY: bool;

    /// What the rollouts of the phase must carry.
    fn requirements(&self) -> TrajectoryRequirements;

    /// Updates completed (the phase's iteration).
    fn iteration(&self) -> u64;

    /// The acting policy in `hover_core::policy`'s format.
    fn export_acting_policy(&self) -> Result<Vec<u8>, TrainError>;

    fn checkpoint(&self) -> Result<Checkpoint, TrainError>;

    /// One update on a batch assembled from `chunks`.
    fn update(&mut self, chunks: &[TrajectoryChunk]) -> Result<Update, TrainError>;
}

/// What one update reports.
pub struct Update {
    /// Samples the batch held.
    pub samples: usize,
    /// The values of [`PhaseLearner::COLUMNS`], in order.
    pub values: Vec<f64>,
    /// The learner's part of the progress line on the console.
    pub summary: String,
}

/// Whether the phase goes on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PhaseEnd {
    Continue,
    /// Its target iterations or its time is reached, or its end was asked for: save the phase-end
    /// checkpoint.
    Reached,
    /// The run moved on without this learner (another incarnation ended the phase, or the run stopped).
    Left,
}

/// A batch of chunks for one update.
pub struct Gathered {
    pub chunks: Vec<TrajectoryChunk>,
    /// Mean versions the chunks' policies were behind the latest.
    pub policy_lag: f64,
    /// Chunks dropped as stale since the phase started.
    pub stale_chunks: u64,
}

/// Where a phase runs: where rollouts come from, where checkpoints go, and when the phase ends.
pub trait PhaseHost {
    type Error: From<TrainError>;

    /// Makes `policy`, of the learner at `iteration`, the acting policy.
    fn publish(&mut self, iteration: u64, policy: Vec<u8>) -> Result<(), Self::Error>;

    /// Whether the phase goes on at `iteration`.
    fn phase_end(&mut self, iteration: u64) -> PhaseEnd;

    /// One batch of at least `samples` samples, from the acting policy (or an earlier version where the
    /// learner is not [`PhaseLearner::ON_POLICY`]); `None` when none came this time (ask
    /// [`Self::phase_end`] again).
    fn gather(&mut self, samples: usize) -> Result<Option<Gathered>, Self::Error>;

    /// Keeps a checkpoint of `iteration` on the schedule.
    fn save(&mut self, iteration: u64, checkpoint: &Checkpoint, policy: Vec<u8>) -> Result<(), Self::Error>;

    /// Keeps the phase-end checkpoint, once the phase has reached its end.
    fn end_phase(&mut self, iteration: u64, checkpoint: &Checkpoint, policy: Vec<u8>) -> Result<(), Self::Error>;

    /// Called after each update with its curve row and the chunks it used.
    fn after_update(&mut self, record: &IterationRecord, chunks: &[TrajectoryChunk]);
}

/// How a phase's loop ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outcome {
    /// The phase-end checkpoint was kept.
    Ended,
    /// The run moved on without it.
    Left,
}

/// The parts of the schedule the loop follows.
#[derive(Clone, Copy, Debug)]
pub struct PhaseSchedule {
    /// Samples per update (environments × steps per environment).
    pub samples: usize,
    /// A checkpoint every this many iterations (0: only at the phase's end).
    pub checkpoint_interval: u64,
    /// The phase's target iterations (no periodic checkpoint at the target: the phase-end one is kept).
    pub target_iterations: u64,
}

/// Runs one phase of `learner` on `host` until it ends or the run moves on, writing one curve row per
/// update into `progress` and passing it to `report`.
pub fn run_phase<L: PhaseLearner, H: PhaseHost>(
    learner: &mut L,
    host: &mut H,
    progress: &mut ProgressLog,
    schedule: PhaseSchedule,
    mut report: impl FnMut(&IterationRecord),
) -> Result<Outcome, H::Error> {
    let started = Instant::now();
    loop {
        host.publish(learner.iteration(), learner.export_acting_policy()?)?;
        match host.phase_end(learner.iteration()) {
            PhaseEnd::Continue => {}
            PhaseEnd::Left => return Ok(Outcome::Left),
            PhaseEnd::Reached => {
                host.end_phase(
                    learner.iteration(),
                    &learner.checkpoint()?,
                    learner.export_acting_policy()?,
                )?;
                return Ok(Outcome::Ended);
            }
        }
        let iteration_started = Instant::now();
        let Some(gathered) = host.gather(schedule.samples)? else {
            continue;
        };
        let update = learner.update(&gathered.chunks)?;
        let record = IterationRecord::of::<L>(
            learner.iteration(),
            &gathered,
            update,
            iteration_started.elapsed().as_secs_f64(),
            started.elapsed().as_secs_f64(),
        );
        progress.row(&record.values)?;
        report(&record);
        host.after_update(&record, &gathered.chunks);
        let interval = schedule.checkpoint_interval;
        if interval > 0 && record.iteration.is_multiple_of(interval) && record.iteration < schedule.target_iterations {
            host.save(
                record.iteration,
                &learner.checkpoint()?,
                learner.export_acting_policy()?,
            )?;
        }
    }
}

/// A new curve for learner `L` in `out` (created).
pub(crate) fn create_curve<L: PhaseLearner>(out: &Path) -> Result<ProgressLog, TrainError> {
    std::fs::create_dir_all(out).map_err(|source| TrainError::Io {
        path: out.to_path_buf(),
        source,
    })?;
    let columns = curve_columns::<L>();
    ProgressLog::create(out, L::CURVE, &columns.iter().map(String::as_str).collect::<Vec<_>>())
}

/// The loop's schedule for a phase of `config` with `target_iterations`.
pub(crate) fn phase_schedule(config: &RunConfig, target_iterations: u64) -> PhaseSchedule {
    PhaseSchedule {
        samples: config.env.num_envs * config.schedule.steps_per_env,
        checkpoint_interval: config.schedule.checkpoint_interval,
        target_iterations,
    }
}
