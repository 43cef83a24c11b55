//! The evaluation phase's two ends on the coordinator: choosing the policy and splitting its evaluation
//! into units (`EvalPool`), and, once the actors have sent every unit, writing the merged results as
//! `evaluation.json` in the run directory and as the phase's checkpoint.

use bytes::Bytes;
use hover_actor::eval::policy_input;
use hover_actor::role::RolloutConfig;
use hover_core::file_names::POLICY_FILE;
use hover_core::policy::MlpPolicy;
use hover_core::robot::RobotModel;
use hover_proto::CheckpointMeta;

use super::eval_pool::EvalPool;
use super::service::Run;
use super::RuntimeError;

/// File name of the merged results inside the evaluation checkpoint and the run directory.
pub const EVALUATION_FILE: &str = "evaluation.json";

fn error(message: String) -> RuntimeError {
    RuntimeError::Evaluation(message)
}

/// The units of the evaluation of the run's newest student checkpoint (a phase end first), or of its
/// newest oracle checkpoint when it has no student, for the evaluation phase of `epoch`.
pub fn prepare(run: &Run, epoch: u64) -> Result<EvalPool, RuntimeError> {
    let listing = run.store.list()?;
    let newest = |phase: &str| {
        listing
            .checkpoints
            .iter()
            .filter(|m| m.phase == phase)
            .max_by_key(|m| (m.phase_end, m.iteration, m.created_unix_ms))
    };
    let chosen = newest("distill")
        .or_else(|| newest("oracle"))
        .ok_or_else(|| error("no student (distill) or oracle checkpoint in the store".into()))?;
    let checkpoint = run.store.read(&chosen.id)?;
    let bytes = checkpoint
        .file(POLICY_FILE)
        .ok_or_else(|| error(format!("checkpoint {} has no {POLICY_FILE}", chosen.id)))?;
    let policy = MlpPolicy::from_safetensors(bytes).map_err(|e| error(format!("checkpoint {}: {e}", chosen.id)))?;
    let input =
        policy_input(&policy, &RobotModel::h1()).map_err(|e| error(format!("checkpoint {}: {e}", chosen.id)))?;
    let rollout = RolloutConfig::from_toml(&run.plan.config_toml)?;
    let whole = run
        .plan
        .evaluation
        .eval_config(&rollout.env)
        .map_err(|e| error(format!("[evaluation] of the run config: {e}")))?;
    let pool = EvalPool::new(epoch, &chosen.id, &run.plan.name, input, &whole).map_err(|e| error(e.to_string()))?;
    tracing::info!(
        checkpoint = %chosen.id,
        policy = ?input,
        units = %pool.unit_ids().join(","),
        "evaluating"
    );
    Ok(pool)
}

/// Writes the merged results of the complete `pool` and ends the phase.
pub fn finish(run: &Run, pool: &EvalPool) -> Result<(), RuntimeError> {
    let evaluation = pool.merge().map_err(|e| error(e.to_string()))?;
    let json = serde_json::to_vec_pretty(&evaluation).map_err(|e| error(e.to_string()))?;
    crate::checkpoints::durable::replace_file(&run.run_dir, EVALUATION_FILE, &json)?;
    for mode in &evaluation.file.results.modes {
        let m = &mode.summary.mean.all;
        tracing::info!(
            mode = %mode.mode,
            survival = m.survival,
            mpjpe_mm = m.mpjpe_mm,
            "evaluation result"
        );
    }
    let meta = CheckpointMeta {
        run: run.plan.name.clone(),
        phase: "evaluation".into(),
        iteration: evaluation.units.len() as u64,
        phase_end: true,
        ..Default::default()
    };
    run.store_checkpoint(&meta, &[(EVALUATION_FILE.to_string(), Bytes::from(json))])?;
    run.phase_finished("evaluation")
}
