//! The learner process's side of the phase loop ([`crate::phase::run_phase`]): follows the coordinator's
//! phases, resumes from the newest checkpoint of the running phase, gathers the actors' chunks,
//! publishes versions, uploads checkpoints, and ends a phase by uploading its phase-end checkpoint (the
//! coordinator then moves the run on).

use std::sync::atomic::Ordering;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use bytes::Bytes;
use hover_core::file_names::{ENV_SPEC_FILE, RUN_CONFIG_FILE};
use hover_learner::{Checkpoint, CheckpointManifest, PpoLearner};
use hover_proto::trajectory::{chunk_digest, TrajectoryRequirements};
use hover_proto::{CheckpointMeta, PhaseKind, PhaseState, RunState, RunStatus, TrajectoryChunk};
use prost::Message;
use tokio::sync::mpsc;

use super::link::{self, Client, Report};
use super::service::{is_stale, IntakeRules, Published, Shared};
use super::{LearnerOptions, RoleError, RunWatch};
use crate::log::ProgressLog;
use crate::phase::{
    curve_columns, phase_schedule, run_phase, Gathered, IterationRecord, OracleLearner, PhaseEnd, PhaseHost,
    PhaseLearner, StudentLearner,
};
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
            PhaseKind::OraclePpo => {
                let learner = start_oracle(context, &phase)?;
                follow_phase(context, learner, &state, &mut chunks, &mut run)?;
            }
            PhaseKind::DistillDagger => {
                let learner = start_student(context, &phase)?;
                follow_phase(context, learner, &state, &mut chunks, &mut run)?;
            }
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

/// The newest checkpoint of `phase` in the store, logged, or `None` for a phase that starts new.
fn resume_from(context: &Context, phase: &PhaseState) -> Result<Option<Checkpoint>, RoleError> {
    let newest = newest_checkpoint(context, &phase.name)?;
    if let Some((meta, _)) = &newest {
        tracing::info!(
            phase = %phase.name,
            checkpoint = %meta.id,
            iteration = meta.iteration,
            "resuming from checkpoint"
        );
    }
    Ok(newest.map(|(_, checkpoint)| checkpoint))
}

/// The PPO learner of `phase`: resumed from the phase's newest checkpoint, or new.
fn start_oracle(context: &Context, phase: &PhaseState) -> Result<OracleLearner, RoleError> {
    let observation = context.config.oracle.observation;
    Ok(match resume_from(context, phase)? {
        Some(checkpoint) => OracleLearner::resume(&checkpoint, observation)?,
        None => OracleLearner::new(context.config.ppo.clone(), observation, &context.shared.spec)?,
    })
}

/// The DAgger learner of `phase`, labelled by the newest oracle checkpoint in the store.
fn start_student(context: &Context, phase: &PhaseState) -> Result<StudentLearner, RoleError> {
    let (oracle_meta, oracle_checkpoint) = newest_checkpoint(context, "oracle")?
        .ok_or_else(|| RoleError::Protocol("distillation needs an oracle checkpoint, and the store has none".into()))?;
    let oracle = PpoLearner::from_checkpoint(&oracle_checkpoint)?;
    tracing::info!(oracle_checkpoint = %oracle_meta.id, "distilling");
    let env = &context.config.env;
    Ok(match resume_from(context, phase)? {
        Some(checkpoint) => StudentLearner::resume(&checkpoint, oracle, env)?,
        None => StudentLearner::new(context.config.dagger.clone(), oracle, env, &context.shared.spec)?,
    })
}

/// Runs the phase loop for `learner` on the actors' chunks until the run moves on.
fn follow_phase<L: PhaseLearner>(
    context: &Context,
    mut learner: L,
    state: &RunState,
    chunks: &mut mpsc::Receiver<TrajectoryChunk>,
    run: &mut RunWatch,
) -> Result<(), RoleError> {
    let phase = state.phase.clone().unwrap_or_default();
    let columns = curve_columns::<L>();
    let columns: Vec<&str> = columns.iter().map(String::as_str).collect();
    let mut progress = ProgressLog::append(&context.options.out, L::CURVE, &columns)?;
    // Off-policy phases take any version this learner published; a version newer than the latest
    // (published before a restart) stays stale.
    let max_policy_lag = if L::ON_POLICY {
        context.options.max_policy_lag
    } else {
        u64::MAX
    };
    open_intake(context, state.epoch, learner.requirements(), max_policy_lag, chunks);
    let mut host = ActorsHost {
        context,
        phase: phase.clone(),
        network: L::NETWORK.name(),
        epoch: state.epoch,
        version_base: version_base(),
        max_policy_lag,
        chunks,
        run,
    };
    let schedule = phase_schedule(&context.config, phase.target_iterations);
    run_phase(&mut learner, &mut host, &mut progress, schedule, |_| {})?;
    Ok(())
}

/// The phase loop's host in the learner process: the actors' chunks, the coordinator's store and phase
/// ends.
struct ActorsHost<'a> {
    context: &'a Context,
    phase: PhaseState,
    network: &'static str,
    epoch: u64,
    version_base: u64,
    max_policy_lag: u64,
    chunks: &'a mut mpsc::Receiver<TrajectoryChunk>,
    run: &'a mut RunWatch,
}

impl PhaseHost for ActorsHost<'_> {
    type Error = RoleError;

    fn publish(&mut self, iteration: u64, policy: Vec<u8>) -> Result<(), RoleError> {
        publish(
            self.context,
            self.version_base + iteration,
            self.network,
            iteration,
            policy,
        );
        Ok(())
    }

    fn phase_end(&mut self, iteration: u64) -> PhaseEnd {
        let current = self.run.borrow().clone();
        if current.epoch != self.epoch {
            PhaseEnd::Left
        } else if phase_should_end(&current, self.phase.target_iterations, iteration) {
            PhaseEnd::Reached
        } else {
            PhaseEnd::Continue
        }
    }

    fn gather(&mut self, samples: usize) -> Result<Option<Gathered>, RoleError> {
        let gathered = gather(
            self.context,
            self.epoch,
            samples,
            self.max_policy_lag,
            self.chunks,
            self.run,
        );
        if gathered.is_none() && self.run.borrow().status() == RunStatus::Paused {
            wait_for_change(self.context, self.run);
        }
        Ok(gathered.map(|(chunks, policy_lag)| Gathered {
            chunks,
            policy_lag,
            stale_chunks: self.context.shared.counters.stale.load(Ordering::Relaxed),
        }))
    }

    fn save(&mut self, iteration: u64, checkpoint: &Checkpoint, policy: Vec<u8>) -> Result<(), RoleError> {
        upload(self.context, &self.phase, iteration, false, checkpoint, policy)?;
        Ok(())
    }

    fn end_phase(&mut self, iteration: u64, checkpoint: &Checkpoint, policy: Vec<u8>) -> Result<(), RoleError> {
        close_intake(self.context);
        upload(self.context, &self.phase, iteration, true, checkpoint, policy)?;
        wait_for_next_phase(self.context, self.epoch, self.run);
        Ok(())
    }

    fn after_update(&mut self, record: &IterationRecord, chunks: &[TrajectoryChunk]) {
        let value = |column: &str| record.value(column).unwrap_or(0.0);
        let (mean_return, mean_length) = (value("Train/mean_reward"), value("Train/mean_episode_length"));
        let (fps, lag, stale) = (
            value("Perf/total_fps"),
            value("Perf/policy_lag"),
            value("Perf/stale_chunks"),
        );
        tracing::info!(
            phase = %self.phase.name,
            iteration = record.iteration,
            target = self.phase.target_iterations,
            mean_return,
            mean_length,
            update = %record.summary,
            steps_per_s = fps.round(),
            policy_lag = lag,
            stale,
            chunks = %chunks.iter().map(chunk_digest).collect::<Vec<_>>().join(","),
            "iteration"
        );
        report(
            self.context,
            self.version_base + record.iteration,
            &[
                ("iteration", record.iteration as f64),
                ("mean_reward", mean_return),
                ("mean_episode_length", mean_length),
                ("fps", fps),
                ("policy_lag", lag),
                ("stale_chunks", stale),
            ],
        );
    }
}
