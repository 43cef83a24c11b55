//! The learner's training loop: follows the coordinator's phases, resumes from the newest checkpoint of
//! the running phase, trains on the actors' chunks, publishes versions, uploads checkpoints, and ends a
//! phase by uploading its phase-end checkpoint (the coordinator then moves the run on).

use std::sync::atomic::Ordering;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use bytes::Bytes;
use hover_core::file_names::{ENV_SPEC_FILE, RUN_CONFIG_FILE};
use hover_learner::{Checkpoint, CheckpointManifest};
use hover_proto::trajectory::{chunk_digest, TrajectoryRequirements};
use hover_proto::{CheckpointMeta, PhaseKind, PhaseState, RunState, RunStatus, TrajectoryChunk};
use prost::Message;
use tokio::sync::mpsc;

use super::distill_phase::StudentLearner;
use super::link::{self, Client, Report};
use super::oracle_phase::OracleLearner;
use super::phase_learner::PhaseLearner;
use super::service::{is_stale, IntakeRules, Published, Shared};
use super::{LearnerOptions, RoleError, RunWatch};
use crate::log::ProgressLog;
use crate::{RunConfig, POLICY_FILE};

/// Names of a learner checkpoint's files inside a store checkpoint.
pub const LEARNER_MANIFEST_FILE: &str = "learner_manifest.json";
pub const LEARNER_TENSORS_FILE: &str = "state.safetensors";

pub struct Context {
    pub config: RunConfig,
    pub options: LearnerOptions,
    pub shared: Arc<Shared>,
    pub client: Client,
    pub report: Arc<Mutex<Report>>,
    pub runtime: tokio::runtime::Handle,
}

/// Columns every phase's curve starts with.
const LEADING_COLUMNS: [&str; 4] = [
    "iteration",
    "Train/mean_reward",
    "Train/mean_episode_length",
    "Train/survival",
];

/// Columns every phase's curve ends with.
const TRAILING_COLUMNS: [&str; 3] = ["Perf/total_fps", "Perf/policy_lag", "Perf/stale_chunks"];

/// Follows the run until it completes.
pub fn follow(
    context: &Context,
    mut chunks: mpsc::Receiver<TrajectoryChunk>,
    mut run: RunWatch,
) -> Result<(), RoleError> {
    loop {
        let state = run.borrow_and_update().clone();
        let phase = state.phase.clone().unwrap_or_default();
        match state.status() {
            RunStatus::Completed | RunStatus::Failed => {
                tracing::info!(status = state.status().as_str_name(), "run ended");
                return Ok(());
            }
            RunStatus::Running | RunStatus::Paused => {}
            _ => {
                wait_for_change(context, &mut run);
                continue;
            }
        }
        match phase.kind() {
            PhaseKind::OraclePpo => run_phase::<OracleLearner>(context, &state, &mut chunks, &mut run)?,
            PhaseKind::DistillDagger => run_phase::<StudentLearner>(context, &state, &mut chunks, &mut run)?,
            _ => {
                close_intake(context);
                wait_for_change(context, &mut run);
            }
        }
    }
}

fn wait_for_change(context: &Context, run: &mut RunWatch) {
    let _ = context
        .runtime
        .block_on(async { tokio::time::timeout(Duration::from_secs(1), run.changed()).await });
}

fn close_intake(context: &Context) {
    context.shared.rules.lock().expect("rules lock").closed = true;
}

fn open_intake(
    context: &Context,
    epoch: u64,
    requirements: TrajectoryRequirements,
    max_policy_lag: u64,
    chunks: &mut mpsc::Receiver<TrajectoryChunk>,
) {
    *context.shared.rules.lock().expect("rules lock") = IntakeRules {
        epoch,
        steps: context.config.schedule.steps_per_env as u32,
        requirements,
        max_policy_lag,
        closed: false,
    };
    while chunks.try_recv().is_ok() {}
}

/// Versions start from the process's start time so that a restarted learner's versions never collide
/// with those published before (chunks of the old versions are then stale).
fn version_base() -> u64 {
    let seconds = SystemTime::now().duration_since(UNIX_EPOCH).map_or(0, |d| d.as_secs());
    seconds << 20
}

fn publish(context: &Context, version: u64, network: &str, iteration: u64, safetensors: Vec<u8>) {
    context.shared.policy.send_replace(Some(Published {
        version,
        network: network.to_string(),
        iteration,
        safetensors: Bytes::from(safetensors),
    }));
}

/// Retries `call` while the coordinator cannot be reached (it may be restarting), for up to two minutes.
fn with_retry<T>(what: &str, mut call: impl FnMut() -> Result<T, RoleError>) -> Result<T, RoleError> {
    let deadline = Instant::now() + Duration::from_secs(120);
    loop {
        match call() {
            Err(error) if error.is_transient() && Instant::now() < deadline => {
                tracing::warn!(call = what, %error, "retrying");
                std::thread::sleep(Duration::from_millis(500));
            }
            result => return result,
        }
    }
}

/// The newest checkpoint of `phase` from the coordinator's store, as a learner checkpoint.
pub(super) fn newest_checkpoint(
    context: &Context,
    phase: &str,
) -> Result<Option<(CheckpointMeta, Checkpoint)>, RoleError> {
    with_retry("reading checkpoints", || newest_checkpoint_once(context, phase))
}

fn newest_checkpoint_once(context: &Context, phase: &str) -> Result<Option<(CheckpointMeta, Checkpoint)>, RoleError> {
    let mut client = context.client.clone();
    context.runtime.block_on(async {
        let Some(meta) = link::newest_of_phase(&mut client, phase).await? else {
            return Ok(None);
        };
        let files = link::pull(&mut client, &meta.id).await?;
        let file = |name: &str| {
            files
                .iter()
                .find(|(n, _)| n == name)
                .map(|(_, data)| data.clone())
                .ok_or_else(|| RoleError::Protocol(format!("checkpoint {}: file {name} missing", meta.id)))
        };
        let manifest: CheckpointManifest = serde_json::from_slice(&file(LEARNER_MANIFEST_FILE)?)
            .map_err(|e| RoleError::Protocol(format!("checkpoint {}: {LEARNER_MANIFEST_FILE}: {e}", meta.id)))?;
        let checkpoint = Checkpoint {
            manifest,
            tensors: file(LEARNER_TENSORS_FILE)?.to_vec(),
        };
        checkpoint.verify()?;
        Ok(Some((meta, checkpoint)))
    })
}

fn upload(
    context: &Context,
    phase: &PhaseState,
    iteration: u64,
    phase_end: bool,
    checkpoint: &Checkpoint,
    policy: Vec<u8>,
) -> Result<CheckpointMeta, RoleError> {
    let manifest = serde_json::to_vec_pretty(&checkpoint.manifest)
        .map_err(|e| RoleError::Protocol(format!("serialising the checkpoint manifest: {e}")))?;
    let files = vec![
        (LEARNER_MANIFEST_FILE.to_string(), manifest),
        (LEARNER_TENSORS_FILE.to_string(), checkpoint.tensors.clone()),
        (POLICY_FILE.to_string(), policy),
        (ENV_SPEC_FILE.to_string(), context.shared.spec.encode_to_vec()),
        (RUN_CONFIG_FILE.to_string(), context.config.to_toml()?.into_bytes()),
    ];
    let meta = CheckpointMeta {
        run: context.config.name.clone(),
        phase: phase.name.clone(),
        iteration,
        phase_end,
        ..Default::default()
    };
    let stored = with_retry("uploading a checkpoint", || {
        let mut client = context.client.clone();
        context.runtime.block_on(link::upload(
            &mut client,
            &context.shared.limits,
            meta.clone(),
            files.clone(),
        ))
    })?;
    tracing::info!(checkpoint = %stored.id, phase = %phase.name, iteration, phase_end, "checkpoint uploaded");
    Ok(stored)
}

/// Chunks for one batch of at least `samples` samples; `None` when the phase changed meanwhile.
/// Chunks that went stale while queued are dropped and counted.
fn gather(
    context: &Context,
    epoch: u64,
    samples: usize,
    max_policy_lag: u64,
    chunks: &mut mpsc::Receiver<TrajectoryChunk>,
    run: &mut RunWatch,
) -> Option<(Vec<TrajectoryChunk>, f64)> {
    let mut batch = Vec::new();
    let mut have = 0;
    let mut lag_sum = 0.0;
    while have < samples {
        {
            let state = run.borrow();
            if state.epoch != epoch || state.status() != RunStatus::Running {
                return None;
            }
        }
        let received = context
            .runtime
            .block_on(async { tokio::time::timeout(Duration::from_millis(200), chunks.recv()).await });
        let Ok(Some(chunk)) = received else { continue };
        let latest = context.shared.latest_version();
        if is_stale(chunk.policy_version, latest, max_policy_lag) {
            context.shared.counters.stale.fetch_add(1, Ordering::Relaxed);
            continue;
        }
        lag_sum += (latest - chunk.policy_version) as f64;
        have += (chunk.steps * chunk.envs) as usize;
        batch.push(chunk);
    }
    let lag = lag_sum / batch.len().max(1) as f64;
    Some((batch, lag))
}

/// Episode means over the chunks' finished episodes: return, length, survival.
fn episode_means(chunks: &[TrajectoryChunk]) -> (f64, f64, f64) {
    let episodes: Vec<_> = chunks.iter().flat_map(|c| c.episodes.iter()).collect();
    if episodes.is_empty() {
        return (0.0, 0.0, 0.0);
    }
    let n = episodes.len() as f64;
    (
        episodes.iter().map(|e| f64::from(e.total_reward)).sum::<f64>() / n,
        episodes.iter().map(|e| f64::from(e.length)).sum::<f64>() / n,
        episodes.iter().filter(|e| e.survived).count() as f64 / n,
    )
}

fn report(context: &Context, version: u64, gauges: &[(&str, f64)]) {
    let mut report = context.report.lock().expect("report lock");
    report.stats.policy_version = version;
    report.stats.chunks_dropped = context.shared.counters.stale.load(Ordering::Relaxed);
    report.stats.chunks_sent = context.shared.counters.accepted.load(Ordering::Relaxed);
    for (name, value) in gauges {
        report.gauges.insert(name.to_string(), *value);
    }
}

fn phase_should_end(state: &RunState, target: u64, iteration: u64) -> bool {
    iteration >= target || state.phase.as_ref().is_some_and(|p| p.end_requested)
}

/// Waits until the coordinator has moved on from `epoch`.
fn wait_for_next_phase(context: &Context, epoch: u64, run: &mut RunWatch) {
    while run.borrow().epoch == epoch && run.borrow().status() == RunStatus::Running {
        wait_for_change(context, run);
    }
}

/// The learner of `phase`: resumed from the newest checkpoint of the phase in the store, or new.
pub(super) fn resume_or_new<L>(
    context: &Context,
    phase: &PhaseState,
    resume: impl FnOnce(&Checkpoint) -> Result<L, RoleError>,
    new: impl FnOnce() -> Result<L, RoleError>,
) -> Result<L, RoleError> {
    match newest_checkpoint(context, &phase.name)? {
        Some((meta, checkpoint)) => {
            tracing::info!(
                phase = %phase.name,
                checkpoint = %meta.id,
                iteration = meta.iteration,
                "resuming from checkpoint"
            );
            resume(&checkpoint)
        }
        None => new(),
    }
}

/// One phase of the run, whatever its learner: publish the acting policy, end the phase when its target
/// is reached or the coordinator asks (uploading the phase-end checkpoint), else gather a batch, update,
/// write the curve's row and upload a checkpoint on the schedule. Returns when the run has moved on.
fn run_phase<L: PhaseLearner>(
    context: &Context,
    state: &RunState,
    chunks: &mut mpsc::Receiver<TrajectoryChunk>,
    run: &mut RunWatch,
) -> Result<(), RoleError> {
    let phase = state.phase.clone().unwrap_or_default();
    let config = &context.config;
    let mut learner = L::start(context, &phase)?;
    let target = phase.target_iterations;
    let base = version_base();
    let columns: Vec<&str> = LEADING_COLUMNS
        .iter()
        .chain(L::COLUMNS)
        .chain(&TRAILING_COLUMNS)
        .copied()
        .collect();
    let mut progress = ProgressLog::append(&context.options.out, L::CURVE, &columns)?;
    // Off-policy phases take any version this learner published; a version newer than the latest
    // (published before a restart) stays stale.
    let max_policy_lag = if L::ON_POLICY {
        context.options.max_policy_lag
    } else {
        u64::MAX
    };
    open_intake(context, state.epoch, L::requirements(), max_policy_lag, chunks);
    let samples = config.env.num_envs * config.schedule.steps_per_env;
    loop {
        let version = base + learner.iteration();
        publish(
            context,
            version,
            L::NETWORK,
            learner.iteration(),
            learner.export_acting_policy()?,
        );
        let current = run.borrow().clone();
        if current.epoch != state.epoch {
            return Ok(());
        }
        if phase_should_end(&current, target, learner.iteration()) {
            close_intake(context);
            upload(
                context,
                &phase,
                learner.iteration(),
                true,
                &learner.checkpoint()?,
                learner.export_acting_policy()?,
            )?;
            wait_for_next_phase(context, state.epoch, run);
            return Ok(());
        }
        let started = Instant::now();
        let Some((batch_chunks, lag)) = gather(context, state.epoch, samples, max_policy_lag, chunks, run) else {
            if run.borrow().status() == RunStatus::Paused {
                wait_for_change(context, run);
            }
            continue;
        };
        let update = learner.update(&batch_chunks)?;
        let iteration = learner.iteration();
        let fps = update.samples as f64 / started.elapsed().as_secs_f64();
        let (mean_return, mean_length, survival) = episode_means(&batch_chunks);
        let stale = context.shared.counters.stale.load(Ordering::Relaxed) as f64;
        debug_assert_eq!(update.values.len(), L::COLUMNS.len());
        let row: Vec<f64> = [iteration as f64, mean_return, mean_length, survival]
            .into_iter()
            .chain(update.values)
            .chain([fps, lag, stale])
            .collect();
        progress.row(&row)?;
        tracing::info!(
            phase = %phase.name,
            iteration,
            target,
            mean_return,
            mean_length,
            update = %update.summary,
            steps_per_s = fps.round(),
            policy_lag = lag,
            stale,
            chunks = %batch_chunks.iter().map(chunk_digest).collect::<Vec<_>>().join(","),
            "iteration"
        );
        report(
            context,
            base + iteration,
            &[
                ("iteration", iteration as f64),
                ("mean_reward", mean_return),
                ("mean_episode_length", mean_length),
                ("fps", fps),
                ("policy_lag", lag),
                ("stale_chunks", stale),
            ],
        );
        let interval = config.schedule.checkpoint_interval;
        if interval > 0 && iteration % interval == 0 && iteration < target {
            upload(
                context,
                &phase,
                iteration,
                false,
                &learner.checkpoint()?,
                learner.export_acting_policy()?,
            )?;
        }
    }
}
