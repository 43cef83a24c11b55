//! The actor's loop: register, follow the run's phase, pull policies, roll out, stream chunks with
//! credit-based backpressure, evaluate units in the evaluation phase; reconnect with exponential backoff
//! on any transport failure.

use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use hover_core::policy::MlpPolicy;
use hover_core::robot::RobotModel;
use hover_proto::auth::AttachBearer;
use hover_proto::coordinator_client::CoordinatorClient;
use hover_proto::credit::CreditWindow;
use hover_proto::learner_client::LearnerClient;
use hover_proto::limits::MessageLimits;
use hover_proto::transfer::reassemble;
use hover_proto::transport::{self, AuthChannel, ClientTls};
use hover_proto::{
    GetPolicyRequest, HeartbeatRequest, ParticipantStats, PhaseKind, PolicyAnnouncement, PolicyChunk, RegisterRequest,
    Role, RunConfigRequest, RunState, RunStatus, TrajectoryAck, TrajectoryChunk, WatchPolicyRequest,
};
use tokio::sync::{mpsc, watch};
use tokio_stream::wrappers::ReceiverStream;
use tokio_stream::StreamExt;

use super::chunk::{encode_rollout, ChunkTag};
use super::config::RolloutConfig;
use super::evaluation::EvaluationPhase;
use super::rollout::{PhaseNetwork, PhaseRollouts};
use super::spec::env_spec;
use super::ActorError;
use crate::env::CurriculaState;

/// Largest policy the actor accepts (bytes).
const MAX_POLICY_BYTES: u64 = 256 * 1024 * 1024;
/// Chunks in flight before the learner's first ack grants credit.
const INITIAL_CREDIT: u32 = 2;

/// How to reach the run.
#[derive(Clone, Debug)]
pub struct ActorOptions {
    /// e.g. `http://127.0.0.1:50051`.
    pub coordinator: String,
    pub token: String,
    /// Stable across restarts of the same actor (e.g. the pod name).
    pub instance_id: String,
    /// Environments of this actor; the run config's `env.num_envs` when `None`.
    pub num_envs: Option<usize>,
    pub limits: MessageLimits,
    /// What the coordinator's and the learner's certificates are checked against (`https://` addresses).
    pub tls: ClientTls,
}

/// What the actor measured, reported in heartbeats.
#[derive(Clone, Debug, Default)]
struct Counters {
    env_steps: u64,
    chunks_sent: u64,
    chunks_dropped: u64,
    policy_version: u64,
    /// Wall time of the actor loop and time inside `VecEnv::step`, over the current phase.
    loop_seconds: f64,
    env_seconds: f64,
    phase_env_steps: u64,
    mean_episode_return: f64,
    /// Where the curricula stood at the last rollout, and for which epoch and network, so that an actor
    /// that reconnects within a phase continues them instead of starting them over.
    curricula: Option<(u64, String, CurriculaState)>,
}

impl Counters {
    fn stats(&self) -> ParticipantStats {
        let rate = |s: f64| if s > 0.0 { self.phase_env_steps as f64 / s } else { 0.0 };
        ParticipantStats {
            env_steps: self.env_steps,
            steps_per_second: rate(self.loop_seconds),
            policy_version: self.policy_version,
            chunks_sent: self.chunks_sent,
            chunks_dropped: self.chunks_dropped,
            gauges: [
                ("raw_env_steps_per_second".to_string(), rate(self.env_seconds)),
                ("mean_episode_return".to_string(), self.mean_episode_return),
            ]
            .into(),
        }
    }
}

/// Runs the actor until the run completes (Ok) or a fatal error; transient failures are retried with
/// exponential backoff (0.2 s doubling to 5 s).
pub async fn run_actor(options: ActorOptions) -> Result<(), ActorError> {
    let mut delay = Duration::from_millis(200);
    loop {
        let started = Instant::now();
        match session(&options).await {
            Ok(()) => return Ok(()),
            Err(error) if error.is_fatal() => return Err(error),
            Err(error) => {
                if started.elapsed() > Duration::from_secs(10) {
                    delay = Duration::from_millis(200);
                }
                tracing::warn!(actor = %options.instance_id, %error, retry_in = ?delay, "coordinator unreachable");
                tokio::time::sleep(delay).await;
                delay = (delay * 2).min(Duration::from_secs(5));
            }
        }
    }
}

fn rpc(call: &'static str) -> impl FnOnce(tonic::Status) -> ActorError {
    move |status| ActorError::Rpc { call, status }
}

/// One connection to the coordinator: register, heartbeat in the background, run phases.
async fn session(options: &ActorOptions) -> Result<(), ActorError> {
    let auth = AttachBearer::new(&options.token).map_err(|e| ActorError::Refused(e.to_string()))?;
    let channel = transport::connect(
        &options.coordinator,
        Some(&options.tls),
        transport::DEFAULT_CONNECT_TIMEOUT,
    )
    .await?;
    let mut coordinator = transport::coordinator_client(channel, auth.clone(), options.limits);
    let config_text = coordinator
        .get_run_config(RunConfigRequest {})
        .await
        .map_err(rpc("GetRunConfig"))?
        .into_inner()
        .run_config_toml;
    let mut config = RolloutConfig::from_toml(&config_text)?;
    // The learner updates on the run config's `env.num_envs` environments' worth of steps.
    let batch_envs = config.env.num_envs;
    if let Some(n) = options.num_envs {
        config.env.num_envs = n;
    }
    let fills_a_batch = config.env.num_envs >= batch_envs;
    let model = RobotModel::h1();
    let reply = coordinator
        .register(RegisterRequest {
            role: Role::Actor as i32,
            instance_id: options.instance_id.clone(),
            env_spec: Some(env_spec(&model, &config.env)?),
            advertise_address: String::new(),
        })
        .await
        .map_err(|status| match status.code() {
            tonic::Code::FailedPrecondition | tonic::Code::Unauthenticated => {
                ActorError::Refused(status.message().into())
            }
            _ => ActorError::Rpc {
                call: "Register",
                status,
            },
        })?
        .into_inner();
    let id = reply.assigned_id.clone();
    tracing::info!(actor = %id, environments = config.env.num_envs, "registered");
    let counters = Arc::new(Mutex::new(Counters::default()));
    let (run_tx, run_rx) = watch::channel((reply.run.clone().unwrap_or_default(), reply.learner_address.clone()));
    let heartbeat = tokio::spawn(heartbeats(
        coordinator.clone(),
        id.clone(),
        Duration::from_millis(u64::from(reply.heartbeat_interval_ms.max(50))),
        counters.clone(),
        run_tx,
    ));
    let result = follow_phases(
        options,
        &id,
        &model,
        &config,
        fills_a_batch,
        &auth,
        &coordinator,
        run_rx,
        &counters,
    )
    .await;
    heartbeat.abort();
    result
}

/// Sends heartbeats; publishes the run state and learner address; ends (closing `run`) when the
/// coordinator asks to re-register or cannot be reached.
async fn heartbeats(
    mut coordinator: CoordinatorClient<AuthChannel>,
    id: String,
    interval: Duration,
    counters: Arc<Mutex<Counters>>,
    run: watch::Sender<(RunState, String)>,
) {
    let mut failures = 0;
    loop {
        tokio::time::sleep(interval).await;
        let stats = counters.lock().map(|c| c.stats()).unwrap_or_default();
        match coordinator
            .heartbeat(HeartbeatRequest {
                assigned_id: id.clone(),
                stats: Some(stats),
            })
            .await
        {
            Ok(reply) => {
                failures = 0;
                let reply = reply.into_inner();
                if reply.reregister {
                    return;
                }
                let state = (reply.run.unwrap_or_default(), reply.learner_address);
                run.send_if_modified(|current| {
                    let changed = *current != state;
                    *current = state;
                    changed
                });
            }
            Err(status) => {
                failures += 1;
                tracing::warn!(actor = %id, failures, error = status.message(), "heartbeat failed");
                if failures >= 3 {
                    return;
                }
            }
        }
    }
}

#[allow(clippy::too_many_arguments)]
async fn follow_phases(
    options: &ActorOptions,
    id: &str,
    model: &RobotModel,
    config: &RolloutConfig,
    fills_a_batch: bool,
    auth: &AttachBearer,
    coordinator: &CoordinatorClient<AuthChannel>,
    mut run: watch::Receiver<(RunState, String)>,
    counters: &Arc<Mutex<Counters>>,
) -> Result<(), ActorError> {
    loop {
        let (state, learner) = run.borrow_and_update().clone();
        let phase = state.phase.clone().unwrap_or_default();
        let status = state.status();
        if status == RunStatus::Completed || status == RunStatus::Failed {
            tracing::info!(actor = %id, status = status.as_str_name(), "run ended");
            return Ok(());
        }
        if status == RunStatus::Running && phase.kind() == PhaseKind::Evaluation {
            let evaluation = EvaluationPhase {
                coordinator: coordinator.clone(),
                id,
                model,
                motions: config.motions.load(model)?,
                limits: options.limits,
                epoch: state.epoch,
            };
            evaluation.run(&mut run).await?;
            continue;
        }
        let trains = matches!(phase.kind(), PhaseKind::OraclePpo | PhaseKind::DistillDagger);
        if status != RunStatus::Running || !trains || learner.is_empty() {
            if run.changed().await.is_err() {
                return Err(ActorError::Protocol("lost the coordinator".into()));
            }
            continue;
        }
        let phase_run = PhaseRun {
            options,
            id,
            model,
            config,
            auth,
            counters,
            epoch: state.epoch,
            network: phase_network(phase.kind()),
            fills_a_batch,
            observations: phase.required_observations.clone(),
        };
        match phase_run.run(&learner, &mut run).await {
            Ok(()) => {}
            // The learner may be restarting: keep following the coordinator, try again shortly.
            Err(error @ (ActorError::Transport(_) | ActorError::Rpc { .. } | ActorError::Transfer(_))) => {
                tracing::warn!(actor = %id, %learner, %error, "learner unreachable; retrying");
                tokio::time::sleep(Duration::from_millis(500)).await;
            }
            Err(error) => return Err(error),
        }
        if run.has_changed().is_err() {
            return Err(ActorError::Protocol("lost the coordinator".into()));
        }
    }
}

struct PhaseRun<'a> {
    options: &'a ActorOptions,
    id: &'a str,
    model: &'a RobotModel,
    config: &'a RolloutConfig,
    auth: &'a AttachBearer,
    counters: &'a Arc<Mutex<Counters>>,
    epoch: u64,
    /// The network this phase trains, which alone may act in it.
    network: PhaseNetwork,
    /// Whether one rollout of this actor holds all the steps of a learner update; otherwise other actors
    /// are expected to make up the rest.
    fills_a_batch: bool,
    observations: Vec<String>,
}

struct HeldPolicy {
    version: u64,
    network: String,
    policy: MlpPolicy,
}

impl PhaseRun<'_> {
    /// Rolls out until the run's epoch or status changes (Ok) or the learner fails (Err).
    async fn run(&self, learner: &str, run: &mut watch::Receiver<(RunState, String)>) -> Result<(), ActorError> {
        let channel = transport::connect(learner, Some(&self.options.tls), transport::DEFAULT_CONNECT_TIMEOUT).await?;
        let mut client = transport::learner_client(channel, self.auth.clone(), self.options.limits);
        let Some(mut held) = self.pull_phase_policy(&mut client, run).await? else {
            return Ok(());
        };
        let motions = self.config.motions.load(self.model)?;
        let model = self.model.clone();
        let mut env = tokio::task::block_in_place(|| {
            PhaseRollouts::new(
                &model,
                &self.config.env,
                motions,
                self.network,
                &self.observations,
                self.id,
            )
        })?;
        let saved = self.counters.lock().expect("counters lock").curricula.clone();
        if let Some((epoch, network, state)) = saved {
            if epoch == self.epoch && network == held.network {
                env.restore_curricula(&state);
            }
        }
        tracing::info!(
            actor = %self.id,
            epoch = self.epoch,
            network = %held.network,
            version = held.version,
            "acting"
        );
        {
            let mut c = self.counters.lock().expect("counters lock");
            c.loop_seconds = 0.0;
            c.env_seconds = 0.0;
            c.phase_env_steps = 0;
        }

        let (chunk_tx, chunk_rx) = mpsc::channel::<TrajectoryChunk>(4);
        let mut acks = client
            .push_trajectories(ReceiverStream::new(chunk_rx))
            .await
            .map_err(rpc("PushTrajectories"))?
            .into_inner();
        let mut window = CreditWindow::new(INITIAL_CREDIT);
        let steps = self.config.schedule.steps_per_env;
        // Synchronous PPO: one rollout per policy version, announced by the learner.
        let mut announcements = if self.network == PhaseNetwork::Oracle && self.config.schedule.synchronous_ppo {
            Some(
                client
                    .watch_policy(WatchPolicyRequest {})
                    .await
                    .map_err(rpc("WatchPolicy"))?
                    .into_inner(),
            )
        } else {
            None
        };
        let mut warned_of_a_short_batch = false;
        loop {
            if self.should_stop(run) {
                return Ok(());
            }
            while !window.may_send() {
                let Some(ack) = self.ack_or_stop(&mut acks, run).await? else {
                    return Ok(());
                };
                self.on_ack(&mut window, &ack)?;
                if ack.latest_policy_version > held.version {
                    let Some(newer) = self.pull_phase_policy(&mut client, run).await? else {
                        return Ok(());
                    };
                    held = newer;
                }
                if self.should_stop(run) {
                    return Ok(());
                }
            }
            let started = Instant::now();
            let (rollout, env_seconds) = tokio::task::block_in_place(|| env.roll_out(&held.policy, steps))?;
            let tag = ChunkTag {
                actor_id: self.id.to_string(),
                policy_version: held.version,
                epoch: self.epoch,
            };
            let (per_step, bootstrap) = rollout.floats_per_env();
            let max_envs = self.options.limits.max_envs_per_chunk(steps, per_step, bootstrap);
            if max_envs == 0 {
                return Err(ActorError::Protocol(format!(
                    "one environment's {steps}-step rollout does not fit the message limit of {} bytes",
                    self.options.limits.max_encoding()
                )));
            }
            let chunks = encode_rollout(&rollout, &tag, max_envs).map_err(|e| ActorError::Protocol(e.to_string()))?;
            for mut chunk in chunks {
                while !window.may_send() {
                    let Some(ack) = self.ack_or_stop(&mut acks, run).await? else {
                        return Ok(());
                    };
                    self.on_ack(&mut window, &ack)?;
                }
                chunk.sequence = window.next_to_send().expect("window has room");
                // The chunks were sized to fit; one that does not is a bug to name here, not a transport
                // error at the learner.
                hover_proto::limits::ensure_fits("TrajectoryChunk", &chunk, &self.options.limits)
                    .map_err(|status| ActorError::Protocol(status.message().to_string()))?;
                if chunk_tx.send(chunk).await.is_err() {
                    return Err(ActorError::Protocol("the learner closed the trajectory stream".into()));
                }
                self.counters.lock().expect("counters lock").chunks_sent += 1;
            }
            let returns: Vec<f64> = rollout
                .steps
                .iter()
                .flat_map(|s| s.finished.iter().map(|(_, e)| e.episode_return))
                .collect();
            {
                let mut c = self.counters.lock().expect("counters lock");
                let samples = (steps * env.num_envs()) as u64;
                c.env_steps += samples;
                c.phase_env_steps += samples;
                c.env_seconds += env_seconds;
                c.loop_seconds += started.elapsed().as_secs_f64();
                c.policy_version = held.version;
                c.curricula = Some((self.epoch, held.network.clone(), env.curricula_state()));
                if !returns.is_empty() {
                    c.mean_episode_return = returns.iter().sum::<f64>() / returns.len() as f64;
                }
            }
            if let Some(announcements) = &mut announcements {
                // An actor whose rollout fills the learner's batch waits for the update however long it
                // takes. One that shares the batch with others cannot know they exist: if the learner
                // stays silent much longer than a rollout takes, it is waiting for more steps, and gets
                // another rollout of the same version.
                let patience = if self.fills_a_batch {
                    f64::INFINITY
                } else {
                    (5.0 * started.elapsed().as_secs_f64()).max(1.0)
                };
                match self
                    .wait_for_newer_version(announcements, held.version, patience, run)
                    .await?
                {
                    Wait::Stop => return Ok(()),
                    Wait::Newer => {
                        let Some(newer) = self.pull_phase_policy(&mut client, run).await? else {
                            return Ok(());
                        };
                        held = newer;
                    }
                    Wait::TimedOut => {
                        if !warned_of_a_short_batch {
                            warned_of_a_short_batch = true;
                            tracing::warn!(
                                actor = %self.id,
                                environments = env.num_envs(),
                                "the learner needs more steps per update than this actor's rollout: give the actors \
                                 env.num_envs in all (hover run --local shares it among them)"
                            );
                        }
                    }
                }
            }
        }
    }

    /// Waits until the learner announces a policy of this phase's network newer than `version`, for at
    /// most `patience` seconds.
    async fn wait_for_newer_version(
        &self,
        announcements: &mut tonic::Streaming<PolicyAnnouncement>,
        version: u64,
        patience: f64,
        run: &mut watch::Receiver<(RunState, String)>,
    ) -> Result<Wait, ActorError> {
        let deadline = tokio::time::Instant::now() + Duration::from_secs_f64(patience.min(1e6));
        loop {
            if self.should_stop(run) {
                return Ok(Wait::Stop);
            }
            tokio::select! {
                () = tokio::time::sleep_until(deadline) => return Ok(Wait::TimedOut),
                announcement = announcements.next() => match announcement {
                    Some(Ok(a)) if a.version > version && a.network == self.network.name() => return Ok(Wait::Newer),
                    Some(Ok(_)) => {}
                    Some(Err(status)) => return Err(rpc("WatchPolicy")(status)),
                    None => return Err(ActorError::Protocol("the learner closed the policy announcements".into())),
                },
                changed = run.changed() => {
                    if changed.is_err() {
                        return Err(ActorError::Protocol("lost the coordinator".into()));
                    }
                }
            }
        }
    }

    /// The learner's newest policy of this phase's network, or `None` once the run moved on. Right after
    /// a phase change the learner may still serve the previous phase's policy (the oracle, when
    /// distillation starts): acting with it would fill the phase with the wrong policy's rollouts, and
    /// the environment is built for this phase's network, not for whatever policy came first.
    async fn pull_phase_policy(
        &self,
        client: &mut LearnerClient<AuthChannel>,
        run: &mut watch::Receiver<(RunState, String)>,
    ) -> Result<Option<HeldPolicy>, ActorError> {
        loop {
            let held = pull_policy(client).await?;
            if held.network == self.network.name() {
                return Ok(Some(held));
            }
            if self.should_stop(run) {
                return Ok(None);
            }
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
    }

    /// The learner's next ack, or `None` once the run moved on: a learner that has left the phase sends
    /// no more acks, and waiting for one must not keep the actor from the next phase.
    async fn ack_or_stop(
        &self,
        acks: &mut tonic::Streaming<TrajectoryAck>,
        run: &mut watch::Receiver<(RunState, String)>,
    ) -> Result<Option<TrajectoryAck>, ActorError> {
        loop {
            tokio::select! {
                ack = next_ack(acks) => return ack.map(Some),
                changed = run.changed() => {
                    if changed.is_err() {
                        return Err(ActorError::Protocol("lost the coordinator".into()));
                    }
                    if self.should_stop(run) {
                        return Ok(None);
                    }
                }
            }
        }
    }

    fn should_stop(&self, run: &mut watch::Receiver<(RunState, String)>) -> bool {
        let state = &run.borrow().0;
        state.epoch != self.epoch || state.status() != RunStatus::Running
    }

    fn on_ack(&self, window: &mut CreditWindow, ack: &TrajectoryAck) -> Result<(), ActorError> {
        window.on_ack(ack).map_err(|e| ActorError::Protocol(e.to_string()))?;
        if !ack.accepted {
            self.counters.lock().expect("counters lock").chunks_dropped += 1;
            if !ack.stale {
                tracing::warn!(actor = %self.id, chunk = ack.sequence, reason = %ack.reason, "chunk refused");
            }
        }
        Ok(())
    }
}

async fn next_ack(acks: &mut tonic::Streaming<TrajectoryAck>) -> Result<TrajectoryAck, ActorError> {
    match acks.next().await {
        Some(Ok(ack)) => Ok(ack),
        Some(Err(status)) => Err(ActorError::Rpc {
            call: "PushTrajectories",
            status,
        }),
        None => Err(ActorError::Protocol("the learner ended the trajectory stream".into())),
    }
}

async fn pull_policy(client: &mut LearnerClient<AuthChannel>) -> Result<HeldPolicy, ActorError> {
    let stream = client
        .get_policy(GetPolicyRequest { min_version: 0 })
        .await
        .map_err(rpc("GetPolicy"))?
        .into_inner();
    let done = reassemble::<PolicyChunk, _>(stream, MAX_POLICY_BYTES).await?;
    Ok(HeldPolicy {
        version: done.header.version,
        network: done.header.network.clone(),
        policy: MlpPolicy::from_safetensors(&done.payload)?,
    })
}

/// How a wait for the learner's next policy version ended.
enum Wait {
    Newer,
    TimedOut,
    Stop,
}

/// The network a training phase trains: PPO the oracle, DAgger the student.
fn phase_network(kind: PhaseKind) -> PhaseNetwork {
    if kind == PhaseKind::DistillDagger {
        PhaseNetwork::Student
    } else {
        PhaseNetwork::Oracle
    }
}
