use std::net::SocketAddr;
use std::sync::Mutex;
use std::time::Duration;

use bytes::Bytes;
use hover_proto::auth::{AttachBearer, RequireBearer};
use hover_proto::coordinator_server::Coordinator;
use hover_proto::env_spec::check_env_spec;
use hover_proto::learner_server::Learner;
use hover_proto::limits::MessageLimits;
use hover_proto::trajectory::{validate_trajectory_chunk, TrajectoryRequirements};
use hover_proto::transfer::{reassemble, split, unpack_checkpoint_files};
use hover_proto::transport::{self, AuthChannel, ClientTls, ServerTls};
use hover_proto::*;
use tokio_stream::wrappers::TcpListenerStream;
use tokio_stream::StreamExt;
use tonic::codegen::BoxStream;
use tonic::{Request, Response, Status, Streaming};

pub const TOKEN: &str = "test-token-7f1d";

pub fn spec() -> EnvSpec {
    let slice = |name: &str, offset, len| LayoutSlice {
        name: name.to_string(),
        offset,
        len,
    };
    EnvSpec {
        protocol_version: PROTOCOL_VERSION,
        robot_name: "h1".to_string(),
        joint_names: ["left_hip_yaw", "left_hip_roll", "left_hip_pitch"]
            .map(String::from)
            .to_vec(),
        observations: vec![
            Layout {
                name: "student".to_string(),
                size: 8,
                slices: vec![slice("proprioception", 0, 5), slice("last_action", 5, 3)],
            },
            Layout {
                name: "teacher".to_string(),
                size: 4,
                slices: vec![slice("state", 0, 4)],
            },
        ],
        command: Some(Layout {
            name: "command".to_string(),
            size: 2,
            slices: vec![slice("root_height", 0, 2)],
        }),
        action_size: 3,
        config_hash: "cfg-1".to_string(),
    }
}

/// A well-formed chunk of `steps` steps of `envs` environments carrying the student observation.
pub fn valid_chunk(steps: u32, envs: u32) -> TrajectoryChunk {
    let filled = |name: &str, shape: &[u32]| {
        let count = shape.iter().product::<u32>() as usize;
        let values: Vec<f32> = (0..count).map(|i| (i % 7) as f32 * 0.25 - 0.5).collect();
        Tensor::from_f32(name, shape, &values).unwrap()
    };
    TrajectoryChunk {
        actor_id: "actor-0".to_string(),
        sequence: 0,
        policy_version: 1,
        epoch: 1,
        steps,
        envs,
        env_offset: 0,
        observations: vec![filled("student", &[steps, envs, 8])],
        bootstrap_observations: vec![filled("student", &[envs, 8])],
        actions: Some(filled("actions", &[steps, envs, 3])),
        log_probs: Some(filled("log_probs", &[steps, envs])),
        action_means: Some(filled("action_means", &[steps, envs, 3])),
        action_stds: Some(
            Tensor::from_f32(
                "action_stds",
                &[steps, envs, 3],
                &vec![0.5; (steps * envs * 3) as usize],
            )
            .unwrap(),
        ),
        rewards: Some(filled("rewards", &[steps, envs])),
        terminated: Bytes::from(vec![0u8; (steps * envs) as usize]),
        truncated: Bytes::from(vec![0u8; (steps * envs) as usize]),
        final_observations: Vec::new(),
        episodes: vec![EpisodeStats {
            env_index: 0,
            length: 12,
            total_reward: 3.5,
            ..Default::default()
        }],
        env_gauges: Default::default(),
    }
}

pub fn requirements() -> TrajectoryRequirements {
    TrajectoryRequirements {
        observations: vec!["student".to_string()],
        policy_gradient: true,
    }
}

/// A coordinator that registers through the real spec check and stores one uploaded checkpoint in memory.
pub struct TestCoordinator {
    pub spec: EnvSpec,
    pub limits: MessageLimits,
    pub max_checkpoint_bytes: u64,
    /// Extra bytes put into `Status` replies, to produce an oversized response.
    pub status_padding: usize,
    pub stored: Mutex<Option<(CheckpointHeader, Bytes)>>,
}

impl TestCoordinator {
    pub fn new(limits: MessageLimits) -> Self {
        Self {
            spec: spec(),
            limits,
            max_checkpoint_bytes: 64 << 20,
            status_padding: 0,
            stored: Mutex::new(None),
        }
    }
}

#[tonic::async_trait]
impl Coordinator for TestCoordinator {
    async fn register(&self, request: Request<RegisterRequest>) -> Result<Response<RegisterReply>, Status> {
        let request = request.into_inner();
        check_env_spec(&self.spec, request.env_spec.as_ref())?;
        Ok(Response::new(RegisterReply {
            assigned_id: format!("actor-{}", request.instance_id),
            ..Default::default()
        }))
    }

    async fn status(&self, _: Request<StatusRequest>) -> Result<Response<StatusReply>, Status> {
        let run = RunState {
            message: "x".repeat(self.status_padding),
            ..Default::default()
        };
        Ok(Response::new(StatusReply {
            run: Some(run),
            ..Default::default()
        }))
    }

    async fn upload_checkpoint(
        &self,
        request: Request<Streaming<CheckpointChunk>>,
    ) -> Result<Response<UploadCheckpointReply>, Status> {
        let done = reassemble(request.into_inner(), self.max_checkpoint_bytes).await?;
        unpack_checkpoint_files(&done.header, &done.payload)?;
        let stored = done.header.meta.clone();
        *self.stored.lock().unwrap() = Some((done.header, done.payload));
        Ok(Response::new(UploadCheckpointReply { stored }))
    }

    async fn pull_checkpoint(
        &self,
        _: Request<PullCheckpointRequest>,
    ) -> Result<Response<BoxStream<CheckpointChunk>>, Status> {
        let (header, payload) = self
            .stored
            .lock()
            .unwrap()
            .clone()
            .ok_or_else(|| Status::not_found("no checkpoint"))?;
        let frames: Vec<CheckpointChunk> = split(header, payload, self.limits.chunk_payload_bytes()).collect();
        Ok(Response::new(Box::pin(tokio_stream::iter(frames.into_iter().map(Ok)))))
    }

    async fn get_run_config(&self, _: Request<RunConfigRequest>) -> Result<Response<RunConfigReply>, Status> {
        Err(Status::unimplemented("the test coordinator has no run config"))
    }

    async fn control_phase(&self, _: Request<ControlPhaseRequest>) -> Result<Response<RunState>, Status> {
        Err(Status::unimplemented("the test coordinator has no phases"))
    }
}

/// A learner that validates every pushed chunk and acknowledges it, refusing malformed ones by name, and
/// serves one fixed policy in chunks.
pub struct TestLearner {
    pub spec: EnvSpec,
    pub requirements: TrajectoryRequirements,
    pub limits: MessageLimits,
    pub policy: (PolicyHeader, Bytes),
}

/// The policy the test learner serves: `POLICY_BYTES` bytes at version 5.
pub fn policy() -> (PolicyHeader, Bytes) {
    let bytes: Bytes = (0..POLICY_BYTES)
        .map(|i| (i * 7 % 253) as u8)
        .collect::<Vec<_>>()
        .into();
    let header = PolicyHeader {
        version: 5,
        network: "oracle".to_string(),
        iteration: 40,
        total_size: bytes.len() as u64,
    };
    (header, bytes)
}

pub const POLICY_BYTES: usize = 2 << 20;

#[tonic::async_trait]
impl Learner for TestLearner {
    async fn push_trajectories(
        &self,
        request: Request<Streaming<TrajectoryChunk>>,
    ) -> Result<Response<BoxStream<TrajectoryAck>>, Status> {
        let (spec, requirements) = (self.spec.clone(), self.requirements.clone());
        let acks = request.into_inner().map(move |chunk| {
            let chunk = chunk?;
            let verdict = validate_trajectory_chunk(&chunk, &spec, &requirements);
            Ok(TrajectoryAck {
                sequence: chunk.sequence,
                accepted: verdict.is_ok(),
                reason: verdict.err().map(|error| error.to_string()).unwrap_or_default(),
                credit: 4,
                ..Default::default()
            })
        });
        Ok(Response::new(Box::pin(acks)))
    }

    async fn get_policy(&self, request: Request<GetPolicyRequest>) -> Result<Response<BoxStream<PolicyChunk>>, Status> {
        let (header, bytes) = self.policy.clone();
        if request.get_ref().min_version > header.version {
            return Err(Status::not_found(format!(
                "no policy version >= {}",
                request.get_ref().min_version
            )));
        }
        let frames: Vec<PolicyChunk> = split(header, bytes, self.limits.chunk_payload_bytes()).collect();
        Ok(Response::new(Box::pin(tokio_stream::iter(frames.into_iter().map(Ok)))))
    }
}

/// Serves both services on 127.0.0.1 with an ephemeral port and returns the address.
pub async fn serve(coordinator: TestCoordinator, limits: MessageLimits, tls: Option<ServerTls>) -> SocketAddr {
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let address = listener.local_addr().unwrap();
    let auth = RequireBearer::new(TOKEN).unwrap();
    let learner = TestLearner {
        spec: spec(),
        requirements: requirements(),
        limits,
        policy: policy(),
    };
    let router = transport::server_builder(tls.as_ref())
        .unwrap()
        .add_service(transport::coordinator_service(coordinator, auth.clone(), limits))
        .add_service(transport::learner_service(learner, auth, limits));
    tokio::spawn(router.serve_with_incoming(TcpListenerStream::new(listener)));
    address
}

pub async fn serve_default() -> SocketAddr {
    let limits = MessageLimits::default();
    serve(TestCoordinator::new(limits), limits, None).await
}

pub async fn channel(address: SocketAddr) -> tonic::transport::Channel {
    transport::connect(&format!("http://{address}"), None, Duration::from_secs(5))
        .await
        .unwrap()
}

pub async fn coordinator(
    address: SocketAddr,
    limits: MessageLimits,
) -> coordinator_client::CoordinatorClient<AuthChannel> {
    transport::coordinator_client(channel(address).await, AttachBearer::new(TOKEN).unwrap(), limits)
}

pub async fn learner(address: SocketAddr) -> learner_client::LearnerClient<AuthChannel> {
    learner_with(address, MessageLimits::default()).await
}

pub async fn learner_with(address: SocketAddr, limits: MessageLimits) -> learner_client::LearnerClient<AuthChannel> {
    transport::learner_client(channel(address).await, AttachBearer::new(TOKEN).unwrap(), limits)
}

pub fn register_request(env_spec: EnvSpec) -> RegisterRequest {
    RegisterRequest {
        role: Role::Actor as i32,
        instance_id: "host-1".to_string(),
        env_spec: Some(env_spec),
        advertise_address: String::new(),
    }
}

#[allow(dead_code)]
pub fn client_tls(ca_pem: &str) -> ClientTls {
    ClientTls {
        ca_pem: Some(ca_pem.as_bytes().to_vec()),
        domain: Some("localhost".to_string()),
    }
}
