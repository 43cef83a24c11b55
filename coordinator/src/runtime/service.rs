//! The coordinator's gRPC service and the run it owns.

use std::path::PathBuf;
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant};

use bytes::Bytes;
use hover_proto::coordinator_server::Coordinator;
use hover_proto::env_spec::check_env_spec;
use hover_proto::limits::MessageLimits;
use hover_proto::{
    CheckpointChunk, CheckpointMeta, ClaimEvaluationReply, ClaimEvaluationRequest, ControlPhaseRequest, EnvSpec,
    HeartbeatReply, HeartbeatRequest, ListCheckpointsReply, ListCheckpointsRequest, PhaseControl, PhaseKind,
    PullCheckpointRequest, RegisterReply, RegisterRequest, Role, RunConfigReply, RunConfigRequest, RunState, RunStatus,
    StatusReply, StatusRequest, SubmitEvaluationReply, SubmitEvaluationRequest, UploadCheckpointReply, WatchRunRequest,
};
use tokio::sync::watch;
use tokio_stream::wrappers::WatchStream;
use tonic::codegen::BoxStream;
use tonic::{Request, Response, Status, Streaming};

use super::checkpoint_stream;
use super::eval_pool::{EvalPool, PoolError, Submitted};
use super::registry::Registry;
use super::{PersistedRun, RunPlan, RuntimeError};
use crate::checkpoints::{CheckpointRequest, CheckpointStore, StoreError};

/// How long an actor waits before asking again when no evaluation unit is free.
const EVALUATION_RETRY_MS: u32 = 250;

/// The run: plan, persisted state, participants, checkpoints.
pub struct Run {
    pub plan: RunPlan,
    pub run_dir: PathBuf,
    pub store: CheckpointStore,
    pub expected_spec: EnvSpec,
    pub limits: MessageLimits,
    pub heartbeat_interval: Duration,
    inner: Mutex<Inner>,
    broadcast: watch::Sender<RunState>,
}

struct Inner {
    state: PersistedRun,
    registry: Registry,
    last_tick: Instant,
    last_persist: Instant,
    /// The evaluation phase's preparation has started (this epoch).
    evaluating: bool,
    /// The evaluation phase's units, once prepared.
    pool: Option<EvalPool>,
}

impl Run {
    pub fn new(
        plan: RunPlan,
        run_dir: PathBuf,
        store: CheckpointStore,
        expected_spec: EnvSpec,
        state: PersistedRun,
        limits: MessageLimits,
        heartbeat_interval: Duration,
    ) -> Run {
        let broadcast = watch::channel(state.to_wire(&plan.phases)).0;
        Run {
            plan,
            run_dir,
            store,
            expected_spec,
            limits,
            heartbeat_interval,
            inner: Mutex::new(Inner {
                state,
                registry: Registry::default(),
                last_tick: Instant::now(),
                last_persist: Instant::now(),
                evaluating: false,
                pool: None,
            }),
            broadcast,
        }
    }

    fn lock(&self) -> MutexGuard<'_, Inner> {
        self.inner.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
    }

    /// A participant silent for this long is not alive.
    pub fn alive_timeout(&self) -> Duration {
        self.heartbeat_interval * 4
    }

    pub fn run_state(&self) -> RunState {
        self.lock().state.to_wire(&self.plan.phases)
    }

    /// Persists and broadcasts after a change of the run.
    fn changed(&self, inner: &mut Inner) -> Result<(), RuntimeError> {
        inner.state.save(&self.run_dir)?;
        inner.last_persist = Instant::now();
        let wire = inner.state.to_wire(&self.plan.phases);
        self.broadcast.send_if_modified(|current| {
            let changed = *current != wire;
            *current = wire;
            changed
        });
        Ok(())
    }

    /// Moves to the phase after `finished` (ignored when it is not the current phase).
    pub fn phase_finished(&self, finished: &str) -> Result<(), RuntimeError> {
        let mut inner = self.lock();
        let Some(current) = self.plan.phases.get(inner.state.phase_index) else {
            return Ok(());
        };
        if current.name != finished {
            return Ok(());
        }
        inner.state.phase_index += 1;
        inner.state.epoch += 1;
        inner.state.phase_iteration = 0;
        inner.state.phase_running_s = 0.0;
        inner.state.end_requested = false;
        inner.evaluating = false;
        inner.pool = None;
        if inner.state.phase_index >= self.plan.phases.len() {
            inner.state.phase_index = self.plan.phases.len() - 1;
            inner.state.set_status(RunStatus::Completed);
            tracing::info!(run = %inner.state.run_id, "run completed");
        } else {
            tracing::info!(
                finished = %finished,
                phase = %self.plan.phases[inner.state.phase_index].name,
                epoch = inner.state.epoch,
                "phase starts"
            );
        }
        self.changed(&mut inner)
    }

    /// Marks the run failed with `message`.
    pub fn fail(&self, message: String) -> Result<(), RuntimeError> {
        let mut inner = self.lock();
        tracing::error!(reason = %message, "run failed");
        inner.state.set_status(RunStatus::Failed);
        inner.state.message = message;
        self.changed(&mut inner)
    }

    /// Periodic work: phase clock and time limit, the learner's iteration, forgetting the silent.
    /// Returns true when the evaluation phase should start now.
    pub fn tick(&self) -> Result<bool, RuntimeError> {
        let mut inner = self.lock();
        let now = Instant::now();
        let elapsed = now.duration_since(inner.last_tick).as_secs_f64();
        inner.last_tick = now;
        inner.registry.forget_silent(self.alive_timeout() * 30);
        self.release_dead_leases(&mut inner);
        let running = inner.state.status() == RunStatus::Running;
        let Some(phase) = self.plan.phases.get(inner.state.phase_index).cloned() else {
            return Ok(false);
        };
        let mut changed = false;
        if running {
            inner.state.phase_running_s += elapsed;
            inner.state.run_running_s += elapsed;
            if phase.minutes > 0.0 && inner.state.phase_running_s >= phase.minutes * 60.0 && !inner.state.end_requested
            {
                tracing::info!(phase = %phase.name, minutes = phase.minutes, "phase reached its time limit");
                inner.state.end_requested = true;
                changed = true;
            }
        }
        if let Some(stats) = inner.registry.learner_stats(self.alive_timeout()) {
            if let Some(iteration) = stats.gauges.get("iteration") {
                let iteration = *iteration as u64;
                if phase.kind != PhaseKind::Evaluation && iteration != inner.state.phase_iteration {
                    inner.state.phase_iteration = iteration;
                    changed = true;
                }
            }
        }
        let start_evaluation = running && phase.kind == PhaseKind::Evaluation && !inner.evaluating;
        if start_evaluation {
            inner.evaluating = true;
        }
        if changed || inner.last_persist.elapsed() > Duration::from_secs(2) {
            self.changed(&mut inner)?;
        }
        Ok(start_evaluation)
    }

    /// Frees the evaluation units of actors that stopped heartbeating.
    fn release_dead_leases(&self, inner: &mut Inner) {
        let timeout = self.alive_timeout();
        let Inner { pool, registry, .. } = inner;
        if let Some(pool) = pool.as_mut() {
            for (unit, actor) in pool.release_dead(|actor| registry.is_alive(actor, timeout)) {
                tracing::warn!(%actor, %unit, "actor went silent; its evaluation unit is free again");
            }
        }
    }

    /// Installs the prepared units of the evaluation phase of `pool.epoch` (ignored when the run has moved on).
    pub fn install_pool(&self, pool: EvalPool) {
        let mut inner = self.lock();
        let phase = self.plan.phases.get(inner.state.phase_index);
        if inner.state.epoch == pool.epoch && phase.is_some_and(|p| p.kind == PhaseKind::Evaluation) {
            inner.pool = Some(pool);
        }
    }

    /// The evaluation phase's epoch; FAILED_PRECONDITION outside it (or while the run is not running).
    fn evaluation_epoch(&self, inner: &Inner) -> Result<u64, Status> {
        let phase = self.plan.phases.get(inner.state.phase_index);
        let status = inner.state.status();
        if status != RunStatus::Running || phase.is_none_or(|p| p.kind != PhaseKind::Evaluation) {
            return Err(Status::failed_precondition(format!(
                "the run is not evaluating (phase {}, {})",
                phase.map_or("?", |p| p.name.as_str()),
                status.as_str_name()
            )));
        }
        Ok(inner.state.epoch)
    }

    fn known_actor(inner: &Inner, id: &str) -> Result<(), Status> {
        if inner.registry.role_of(id) == Some(Role::Actor) {
            Ok(())
        } else {
            Err(Status::not_found(format!(
                "assigned_id {id:?} is no registered actor: register again"
            )))
        }
    }

    /// Leases an evaluation unit to actor `id`.
    pub fn claim_evaluation(&self, id: &str) -> Result<ClaimEvaluationReply, Status> {
        let mut inner = self.lock();
        Self::known_actor(&inner, id)?;
        let epoch = self.evaluation_epoch(&inner)?;
        self.release_dead_leases(&mut inner);
        let none = ClaimEvaluationReply {
            epoch,
            retry_after_ms: EVALUATION_RETRY_MS,
            ..Default::default()
        };
        let Some(pool) = inner.pool.as_mut() else {
            return Ok(none);
        };
        let checkpoint_id = pool.checkpoint_id.clone();
        match pool.claim(id) {
            Some(lease) => {
                tracing::info!(unit = %lease.unit, actor = %id, "evaluation unit leased");
                Ok(ClaimEvaluationReply {
                    unit_id: lease.unit,
                    epoch,
                    checkpoint_id,
                    eval_config_json: lease.config_json,
                    retry_after_ms: 0,
                })
            }
            None => Ok(none),
        }
    }

    /// Takes a unit's results; returns the reply and, when this completed the evaluation, the pool to
    /// merge (handed out once).
    pub fn submit_evaluation(
        &self,
        request: &SubmitEvaluationRequest,
    ) -> Result<(SubmitEvaluationReply, Option<EvalPool>), Status> {
        let mut inner = self.lock();
        Self::known_actor(&inner, &request.assigned_id)?;
        let epoch = self.evaluation_epoch(&inner)?;
        let pool = inner
            .pool
            .as_mut()
            .ok_or_else(|| Status::failed_precondition("the evaluation phase has no units yet"))?;
        let outcome = pool
            .submit(
                &request.assigned_id,
                request.epoch,
                &request.unit_id,
                &request.results_json,
            )
            .map_err(|e| match e {
                PoolError::WrongEpoch { .. } => Status::failed_precondition(e.to_string()),
                PoolError::UnknownUnit { .. } => Status::not_found(e.to_string()),
                _ => Status::invalid_argument(e.to_string()),
            })?;
        let (done, total) = pool.progress();
        let mut reply = SubmitEvaluationReply {
            accepted: true,
            reason: String::new(),
            units_done: done as u32,
            units_total: total as u32,
        };
        match outcome {
            Submitted::Accepted => tracing::info!(
                unit = %request.unit_id,
                actor = %request.assigned_id,
                done,
                total,
                epoch,
                "evaluation unit done"
            ),
            Submitted::Duplicate { first_by } => {
                reply.accepted = false;
                reply.reason = format!("unit {} was already submitted by {first_by}", request.unit_id);
            }
        }
        let complete = if pool.is_complete() && !pool.finishing {
            pool.finishing = true;
            Some(pool.clone())
        } else {
            None
        };
        Ok((reply, complete))
    }

    fn control(&self, action: PhaseControl) -> Result<RunState, Status> {
        let mut inner = self.lock();
        let status = inner.state.status();
        match (action, status) {
            (_, RunStatus::Completed | RunStatus::Failed) => {
                return Err(Status::failed_precondition(format!(
                    "the run is {}",
                    status.as_str_name()
                )))
            }
            (PhaseControl::Next, _) => inner.state.end_requested = true,
            (PhaseControl::Pause, _) => inner.state.set_status(RunStatus::Paused),
            (PhaseControl::Resume, _) => inner.state.set_status(RunStatus::Running),
            (PhaseControl::Unspecified, _) => return Err(Status::invalid_argument("action: unspecified")),
        }
        tracing::info!(action = action.as_str_name(), "operator request");
        self.changed(&mut inner).map_err(|e| Status::internal(e.to_string()))?;
        Ok(inner.state.to_wire(&self.plan.phases))
    }

    /// Stores a checkpoint; a phase-end checkpoint of the current phase moves the run on.
    pub fn store_checkpoint(
        &self,
        meta: &CheckpointMeta,
        files: &[(String, Bytes)],
    ) -> Result<CheckpointMeta, StoreError> {
        let readers = files
            .iter()
            .map(|(name, data)| (name.clone(), Box::new(data.as_ref()) as Box<dyn std::io::Read + '_>))
            .collect();
        self.store_checkpoint_from(meta, readers)
    }

    /// Stores a checkpoint whose files are read from `files`, in order (streamed to the store's disk).
    pub fn store_checkpoint_from(
        &self,
        meta: &CheckpointMeta,
        files: Vec<(String, Box<dyn std::io::Read + '_>)>,
    ) -> Result<CheckpointMeta, StoreError> {
        let request = CheckpointRequest {
            run: if meta.run.is_empty() {
                self.plan.name.clone()
            } else {
                meta.run.clone()
            },
            phase: meta.phase.clone(),
            iteration: meta.iteration,
            phase_end: meta.phase_end,
        };
        let manifest = self.store.write_from_readers(&request, files)?;
        tracing::info!(
            checkpoint = %manifest.id,
            phase = %manifest.phase,
            iteration = manifest.iteration,
            phase_end = manifest.phase_end,
            "stored checkpoint"
        );
        Ok(CheckpointMeta::from(&manifest))
    }
}

pub(super) fn store_status(error: StoreError) -> Status {
    match error {
        StoreError::NotFound { .. } => Status::not_found(error.to_string()),
        StoreError::Corrupt { .. } => Status::data_loss(error.to_string()),
        StoreError::InvalidName { .. } | StoreError::NoFiles => Status::invalid_argument(error.to_string()),
        StoreError::Io { .. } => Status::internal(error.to_string()),
    }
}

#[derive(Clone)]
pub struct CoordinatorService {
    pub run: Arc<Run>,
}

#[tonic::async_trait]
impl Coordinator for CoordinatorService {
    async fn get_run_config(&self, _: Request<RunConfigRequest>) -> Result<Response<RunConfigReply>, Status> {
        Ok(Response::new(RunConfigReply {
            run_config_toml: self.run.plan.config_toml.clone(),
        }))
    }

    async fn register(&self, request: Request<RegisterRequest>) -> Result<Response<RegisterReply>, Status> {
        let request = request.into_inner();
        let role = request.role();
        if role == Role::Unspecified {
            return Err(Status::invalid_argument("role: unspecified"));
        }
        if request.instance_id.is_empty() {
            return Err(Status::invalid_argument("instance_id: empty"));
        }
        check_env_spec(&self.run.expected_spec, request.env_spec.as_ref())?;
        if role == Role::Learner && request.advertise_address.is_empty() {
            return Err(Status::invalid_argument(
                "advertise_address: a learner must say where actors reach it",
            ));
        }
        let run = &self.run;
        let (id, learner) = {
            let mut inner = run.lock();
            let id = inner
                .registry
                .register(role, &request.instance_id, &request.advertise_address);
            (
                id,
                inner.registry.learner_address(run.alive_timeout()).unwrap_or_default(),
            )
        };
        tracing::info!(instance = %request.instance_id, id = %id, "registered");
        Ok(Response::new(RegisterReply {
            assigned_id: id,
            run_config_toml: run.plan.config_toml.clone(),
            run: Some(run.run_state()),
            heartbeat_interval_ms: run.heartbeat_interval.as_millis() as u32,
            learner_address: learner,
        }))
    }

    async fn heartbeat(&self, request: Request<HeartbeatRequest>) -> Result<Response<HeartbeatReply>, Status> {
        let request = request.into_inner();
        let run = &self.run;
        let (known, learner) = {
            let mut inner = run.lock();
            let known = inner.registry.heartbeat(&request.assigned_id, request.stats);
            (
                known,
                inner.registry.learner_address(run.alive_timeout()).unwrap_or_default(),
            )
        };
        Ok(Response::new(HeartbeatReply {
            run: Some(run.run_state()),
            reregister: !known,
            learner_address: learner,
        }))
    }

    async fn watch_run(&self, _: Request<WatchRunRequest>) -> Result<Response<BoxStream<RunState>>, Status> {
        let stream = tokio_stream::StreamExt::map(WatchStream::new(self.run.broadcast.subscribe()), Ok);
        Ok(Response::new(Box::pin(stream)))
    }

    async fn status(&self, _: Request<StatusRequest>) -> Result<Response<StatusReply>, Status> {
        let run = &self.run;
        let participants = run.lock().registry.infos(run.alive_timeout());
        Ok(Response::new(StatusReply {
            run: Some(run.run_state()),
            participants,
            latest_checkpoint_id: run.store.latest_id().map_err(store_status)?.unwrap_or_default(),
        }))
    }

    async fn upload_checkpoint(
        &self,
        request: Request<Streaming<CheckpointChunk>>,
    ) -> Result<Response<UploadCheckpointReply>, Status> {
        let stored = checkpoint_stream::receive(self.run.clone(), request.into_inner()).await?;
        Ok(Response::new(UploadCheckpointReply { stored: Some(stored) }))
    }

    async fn list_checkpoints(
        &self,
        request: Request<ListCheckpointsRequest>,
    ) -> Result<Response<ListCheckpointsReply>, Status> {
        let wanted = request.into_inner().run;
        let listing = self.run.store.list().map_err(store_status)?;
        Ok(Response::new(ListCheckpointsReply {
            checkpoints: listing
                .checkpoints
                .iter()
                .filter(|m| wanted.is_empty() || m.run == wanted)
                .map(CheckpointMeta::from)
                .collect(),
            latest_id: self.run.store.latest_id().map_err(store_status)?.unwrap_or_default(),
        }))
    }

    async fn pull_checkpoint(
        &self,
        request: Request<PullCheckpointRequest>,
    ) -> Result<Response<BoxStream<CheckpointChunk>>, Status> {
        let id = request.into_inner().id;
        let store = &self.run.store;
        let id = if id.is_empty() {
            store
                .latest_id()
                .map_err(store_status)?
                .ok_or_else(|| Status::not_found("the store holds no checkpoint yet"))?
        } else {
            id
        };
        let frames = checkpoint_stream::send(self.run.clone(), id, self.run.limits.chunk_payload_bytes()).await?;
        Ok(Response::new(frames))
    }

    async fn control_phase(&self, request: Request<ControlPhaseRequest>) -> Result<Response<RunState>, Status> {
        let action = request.into_inner().action();
        let run = self.run.clone();
        off_the_workers(move || run.control(action)).await.map(Response::new)
    }

    async fn claim_evaluation(
        &self,
        request: Request<ClaimEvaluationRequest>,
    ) -> Result<Response<ClaimEvaluationReply>, Status> {
        let run = self.run.clone();
        let assigned_id = request.into_inner().assigned_id;
        off_the_workers(move || run.claim_evaluation(&assigned_id))
            .await
            .map(Response::new)
    }

    async fn submit_evaluation(
        &self,
        request: Request<SubmitEvaluationRequest>,
    ) -> Result<Response<SubmitEvaluationReply>, Status> {
        let run = self.run.clone();
        let request = request.into_inner();
        let (reply, complete) = off_the_workers(move || run.submit_evaluation(&request)).await?;
        if let Some(pool) = complete {
            let run = self.run.clone();
            tokio::task::spawn_blocking(move || {
                if let Err(error) = super::eval_phase::finish(&run, &pool) {
                    let _ = run.fail(format!("evaluation: {error}"));
                }
            });
        }
        Ok(Response::new(reply))
    }
}

/// Runs `work` on a blocking thread: what changes the run state writes and syncs `run_state.json`
/// under the run's lock, which must not stall the async workers that serve every other call.
pub(super) async fn off_the_workers<T: Send + 'static>(
    work: impl FnOnce() -> Result<T, Status> + Send + 'static,
) -> Result<T, Status> {
    tokio::task::spawn_blocking(work)
        .await
        .map_err(|e| Status::internal(e.to_string()))?
}
