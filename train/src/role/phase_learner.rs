//! What the phase loop needs of a learner: the oracle's PPO learner and the student's DAgger learner
//! both run under the same loop (`phases::run_phase`), which owns publishing, phase ends, checkpoints
//! and the curves.

use hover_learner::Checkpoint;
use hover_proto::trajectory::TrajectoryRequirements;
use hover_proto::{PhaseState, TrajectoryChunk};

use super::phases::Context;
use super::RoleError;

/// A learner that trains one phase of the run on the actors' chunks.
pub trait PhaseLearner: Sized {
    /// The network name its acting policy is published under.
    const NETWORK: &'static str;
    /// The curve's name: `<CURVE>_progress.csv` and `tb/<CURVE>/`.
    const CURVE: &'static str;
    /// The columns of this learner's own values, between the episode means and the throughput columns
    /// every curve has.
    const COLUMNS: &'static [&'static str];
    /// Whether an update needs rollouts of the policy it updates: chunks of versions more than
    /// `--max-policy-lag` behind are then dropped. DAgger's labels are recomputed on arrival, so its
    /// chunks of any earlier version of this learner are used.
    const ON_POLICY: bool;

    /// What the actors stream during the phase.
    fn requirements() -> TrajectoryRequirements;

    /// The learner of `phase`: resumed from the phase's newest checkpoint, or new.
    fn start(context: &Context, phase: &PhaseState) -> Result<Self, RoleError>;

    /// Updates completed (the phase's iteration).
    fn iteration(&self) -> u64;

    /// The acting policy in `hover_core::policy`'s format.
    fn export_acting_policy(&self) -> Result<Vec<u8>, RoleError>;

    fn checkpoint(&self) -> Result<Checkpoint, RoleError>;

    /// One update on a batch assembled from `chunks`.
    fn update(&mut self, chunks: &[TrajectoryChunk]) -> Result<Update, RoleError>;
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
