//! The actor's part of the evaluation phase: lease a unit from the coordinator, fetch the evaluated
//! checkpoint through the checkpoint pull (sha256 of the transfer and of every file verified), evaluate
//! the unit with [`crate::eval::evaluate_policy_bytes`], submit its results, lease the next; when none is
//! free, wait, until the phase changes.

use hover_core::file_names::POLICY_FILE;
use std::sync::Arc;
use std::time::Duration;

use bytes::Bytes;
use hover_core::motion::MotionLibrary;
use hover_core::robot::RobotModel;
use hover_proto::coordinator_client::CoordinatorClient;
use hover_proto::limits::MessageLimits;
use hover_proto::transfer::{reassemble, unpack_checkpoint_files};
use hover_proto::transport::AuthChannel;
use hover_proto::{
    CheckpointChunk, ClaimEvaluationRequest, PullCheckpointRequest, RunState, RunStatus, SubmitEvaluationRequest,
};
use tokio::sync::watch;

use super::ActorError;
use crate::eval::{evaluate_policy_bytes, EvalConfig};

/// Largest checkpoint the actor pulls for evaluation (bytes).
const MAX_CHECKPOINT_BYTES: u64 = 1024 * 1024 * 1024;
/// Room left in a submission for everything but the results.
const SUBMISSION_OVERHEAD_BYTES: usize = 4 * 1024;

fn rpc(call: &'static str) -> impl FnOnce(tonic::Status) -> ActorError {
    move |status| ActorError::Rpc { call, status }
}

/// One actor's evaluation phase (of run epoch `epoch`).
pub(super) struct EvaluationPhase<'a> {
    pub coordinator: CoordinatorClient<AuthChannel>,
    pub id: &'a str,
    pub model: &'a RobotModel,
    pub motions: Arc<MotionLibrary>,
    pub limits: MessageLimits,
    pub epoch: u64,
}

impl EvaluationPhase<'_> {
    /// Evaluates units until the run's epoch or status changes.
    pub async fn run(mut self, run: &mut watch::Receiver<(RunState, String)>) -> Result<(), ActorError> {
        let mut held: Option<(String, Bytes)> = None;
        let mut evaluated = 0usize;
        loop {
            if self.moved_on(run) {
                tracing::info!(actor = %self.id, units_evaluated = evaluated, "evaluation phase over");
                return Ok(());
            }
            let claim = match self
                .coordinator
                .claim_evaluation(ClaimEvaluationRequest {
                    assigned_id: self.id.to_string(),
                })
                .await
            {
                Ok(reply) => reply.into_inner(),
                // The phase ended (or the run paused) since the last heartbeat: follow the run state.
                Err(status) if status.code() == tonic::Code::FailedPrecondition => {
                    wait_for_change(run, Duration::from_millis(500)).await?;
                    continue;
                }
                Err(status) => return Err(rpc("ClaimEvaluation")(status)),
            };
            if claim.epoch != self.epoch {
                // The coordinator is ahead of the last heartbeat: let the run state catch up.
                wait_for_change(run, Duration::from_millis(500)).await?;
                return Ok(());
            }
            if claim.unit_id.is_empty() {
                wait_for_change(run, Duration::from_millis(u64::from(claim.retry_after_ms.max(50)))).await?;
                continue;
            }
            let policy = match &held {
                Some((id, bytes)) if *id == claim.checkpoint_id => bytes.clone(),
                _ => {
                    let bytes = self.pull_policy(&claim.checkpoint_id).await?;
                    held = Some((claim.checkpoint_id.clone(), bytes.clone()));
                    bytes
                }
            };
            let config: EvalConfig = serde_json::from_str(&claim.eval_config_json).map_err(|e| {
                ActorError::Protocol(format!("evaluation unit {}: eval_config_json: {e}", claim.unit_id))
            })?;
            tracing::info!(
                actor = %self.id,
                unit = %claim.unit_id,
                checkpoint = %claim.checkpoint_id,
                "evaluating"
            );
            let (label, model, motions) = (self.id.to_string(), self.model.clone(), self.motions.clone());
            let results =
                tokio::task::spawn_blocking(move || evaluate_policy_bytes(&label, &policy, &model, motions, &config))
                    .await
                    .map_err(|e| ActorError::Protocol(format!("evaluation task: {e}")))??;
            let results_json = serde_json::to_string(&results)
                .map_err(|e| ActorError::Protocol(format!("evaluation unit {}: {e}", claim.unit_id)))?;
            if results_json.len() + SUBMISSION_OVERHEAD_BYTES > self.limits.max_encoding() {
                return Err(ActorError::Protocol(format!(
                    "the results of evaluation unit {} are {} bytes, over the message limit of {} bytes",
                    claim.unit_id,
                    results_json.len(),
                    self.limits.max_encoding()
                )));
            }
            let reply = self
                .coordinator
                .submit_evaluation(SubmitEvaluationRequest {
                    assigned_id: self.id.to_string(),
                    epoch: claim.epoch,
                    unit_id: claim.unit_id.clone(),
                    results_json,
                })
                .await
                .map_err(rpc("SubmitEvaluation"))?
                .into_inner();
            evaluated += 1;
            if reply.accepted {
                tracing::info!(
                    actor = %self.id,
                    unit = %claim.unit_id,
                    done = reply.units_done,
                    total = reply.units_total,
                    "evaluation unit submitted"
                );
            } else {
                tracing::warn!(actor = %self.id, unit = %claim.unit_id, reason = %reply.reason, "evaluation unit not taken");
            }
        }
    }

    fn moved_on(&self, run: &watch::Receiver<(RunState, String)>) -> bool {
        let state = &run.borrow().0;
        state.epoch != self.epoch || state.status() != RunStatus::Running
    }

    /// The policy of checkpoint `id`, pulled from the coordinator and verified.
    async fn pull_policy(&mut self, id: &str) -> Result<Bytes, ActorError> {
        let stream = self
            .coordinator
            .pull_checkpoint(PullCheckpointRequest { id: id.to_string() })
            .await
            .map_err(rpc("PullCheckpoint"))?
            .into_inner();
        // The transfer's trailer sha256 is checked against the payload while reassembling.
        let received = reassemble::<CheckpointChunk, _>(stream, MAX_CHECKPOINT_BYTES).await?;
        let meta = received.header.meta.clone().unwrap_or_default();
        if meta.id != id || !meta.sha256.eq_ignore_ascii_case(&received.sha256) {
            return Err(ActorError::Protocol(format!(
                "pulled checkpoint {:?} (sha256 {}) for {id:?}; its manifest says sha256 {}",
                meta.id, received.sha256, meta.sha256
            )));
        }
        let files = unpack_checkpoint_files(&received.header, &received.payload)?;
        files
            .into_iter()
            .find(|(name, _)| name == POLICY_FILE)
            .map(|(_, bytes)| bytes)
            .ok_or_else(|| ActorError::Protocol(format!("checkpoint {id} has no {POLICY_FILE}")))
    }
}

/// Waits until the run state changes or `timeout` passes; an error when the coordinator is lost.
async fn wait_for_change(run: &mut watch::Receiver<(RunState, String)>, timeout: Duration) -> Result<(), ActorError> {
    match tokio::time::timeout(timeout, run.changed()).await {
        Ok(Err(_)) => Err(ActorError::Protocol("lost the coordinator".into())),
        _ => Ok(()),
    }
}
