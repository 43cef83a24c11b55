//! `pull` against a coordinator over loopback gRPC that serves a real checkpoint store: a deployable
//! checkpoint arrives verified and complete; a wrong token, an unknown id, a checkpoint of another
//! environment and a checkpoint without its environment spec are refused with errors that say so, and
//! leave nothing at the output path.

use crate::common;
use std::path::Path;

use bytes::Bytes;
use hover_coordinator::checkpoints::{CheckpointRequest, CheckpointStore, Retention};
use hover_core::durable::TEMPORARY_PREFIX;
use hover_core::obs::StudentLayout;
use hover_core::robot::RobotModel;
use hover_deploy::policy_files::load_policy;
use hover_deploy::pull::{deployment_env_spec, pull_checkpoint, CheckpointChoice, PullError, PullRequest};
use hover_proto::auth::RequireBearer;
use hover_proto::limits::MessageLimits;
use hover_proto::transfer::split;
use hover_proto::transport::{connect, coordinator_service, DEFAULT_CONNECT_TIMEOUT};
use hover_proto::v1::coordinator_server::Coordinator;
use hover_proto::v1::{
    CheckpointChunk, CheckpointHeader, CheckpointMeta, ListCheckpointsReply, ListCheckpointsRequest,
    PullCheckpointRequest,
};
use prost::Message;
use tokio_stream::wrappers::TcpListenerStream;
use tonic::{Request, Response, Status};

const TOKEN: &str = "test-token";

/// The two checkpoint calls of the coordinator, over a store directory.
struct StoreServer {
    store: CheckpointStore,
}

#[tonic::async_trait]
impl Coordinator for StoreServer {
    async fn list_checkpoints(
        &self,
        request: Request<ListCheckpointsRequest>,
    ) -> Result<Response<ListCheckpointsReply>, Status> {
        let run = request.into_inner().run;
        let listing = self.store.list().map_err(|e| Status::internal(e.to_string()))?;
        Ok(Response::new(ListCheckpointsReply {
            checkpoints: listing
                .checkpoints
                .iter()
                .filter(|m| run.is_empty() || m.run == run)
                .map(CheckpointMeta::from)
                .collect(),
            latest_id: self
                .store
                .latest_id()
                .map_err(|e| Status::internal(e.to_string()))?
                .unwrap_or_default(),
        }))
    }

    async fn pull_checkpoint(
        &self,
        request: Request<PullCheckpointRequest>,
    ) -> Result<Response<tonic::codegen::BoxStream<CheckpointChunk>>, Status> {
        let checkpoint = self
            .store
            .read(&request.into_inner().id)
            .map_err(|e| Status::not_found(e.to_string()))?;
        let payload = Bytes::from(checkpoint.payload());
        let header = CheckpointHeader {
            meta: Some(CheckpointMeta::from(&checkpoint.manifest)),
            total_size: payload.len() as u64,
        };
        let chunks: Vec<Result<CheckpointChunk, Status>> = split(header, payload, 4096).map(Ok).collect();
        Ok(Response::new(Box::pin(tokio_stream::iter(chunks))))
    }
}

struct Fixture {
    runtime: tokio::runtime::Runtime,
    address: String,
    dir: tempfile::TempDir,
    store: CheckpointStore,
}

fn fixture() -> Fixture {
    let dir = tempfile::tempdir().unwrap();
    let (store, _) = CheckpointStore::open(dir.path().join("store"), Retention::default()).unwrap();
    let (served, _) = CheckpointStore::open(dir.path().join("store"), Retention::default()).unwrap();
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(1)
        .enable_all()
        .build()
        .unwrap();
    let listener = runtime.block_on(tokio::net::TcpListener::bind("127.0.0.1:0")).unwrap();
    let address = format!("http://{}", listener.local_addr().unwrap());
    let service = coordinator_service(
        StoreServer { store: served },
        RequireBearer::new(TOKEN).unwrap(),
        MessageLimits::default(),
    );
    runtime.spawn(
        tonic::transport::Server::builder()
            .add_service(service)
            .serve_with_incoming(TcpListenerStream::new(listener)),
    );
    Fixture {
        runtime,
        address,
        dir,
        store,
    }
}

fn policy_bytes(model: &RobotModel, inputs: usize) -> Vec<u8> {
    common::policies::random_weights(9, inputs, &[16], model.num_joints(), 1.0)
        .to_safetensors()
        .unwrap()
}

fn write_checkpoint(store: &CheckpointStore, iteration: u64, files: &[(&str, &[u8])]) -> String {
    let request = CheckpointRequest {
        run: "run-a".into(),
        phase: "distill".into(),
        iteration,
        phase_end: false,
    };
    store.write(&request, files).unwrap().id
}

impl Fixture {
    fn pull(&self, token: &str, checkpoint: CheckpointChoice, out: &Path) -> Result<(), PullError> {
        let request = PullRequest {
            run: "run-a".into(),
            checkpoint,
            out: out.to_path_buf(),
            max_bytes: 64 << 20,
        };
        let expected = deployment_env_spec(&RobotModel::h1()).unwrap();
        self.runtime.block_on(async {
            let channel = connect(&self.address, None, DEFAULT_CONNECT_TIMEOUT).await.unwrap();
            pull_checkpoint(channel, token, &request, &expected).await.map(|_| ())
        })
    }
}

#[test]
fn a_deployable_checkpoint_is_pulled_verified_and_loads() {
    let model = RobotModel::h1();
    let f = fixture();
    let spec = deployment_env_spec(&model).unwrap().encode_to_vec();
    let policy = policy_bytes(&model, StudentLayout::new(&model).student.len());
    write_checkpoint(&f.store, 10, &[("env_spec.pb", &spec), ("policy.safetensors", &policy)]);
    let newest = write_checkpoint(&f.store, 20, &[("env_spec.pb", &spec), ("policy.safetensors", &policy)]);

    let out = f.dir.path().join("pulled");
    f.pull(TOKEN, CheckpointChoice::Latest, &out).unwrap();
    assert_eq!(std::fs::read(out.join("policy.safetensors")).unwrap(), policy);
    let description: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("checkpoint.json")).unwrap()).unwrap();
    assert_eq!(description["id"], newest.as_str());
    assert_eq!(description["iteration"], 20);
    load_policy(&out).expect("the pulled directory is a policy directory");
    assert!(
        std::fs::read_dir(f.dir.path()).unwrap().all(|e| !e
            .unwrap()
            .file_name()
            .to_string_lossy()
            .starts_with(TEMPORARY_PREFIX)),
        "no temporary directory is left behind"
    );

    let again = f.pull(TOKEN, CheckpointChoice::Latest, &out).unwrap_err();
    assert!(matches!(again, PullError::OutExists { .. }), "{again}");
}

#[test]
fn mismatches_are_refused_with_a_clear_error_and_nothing_written() {
    let model = RobotModel::h1();
    let f = fixture();
    let student = StudentLayout::new(&model).student.len();
    let policy = policy_bytes(&model, student);
    let mut other = deployment_env_spec(&model).unwrap();
    other.robot_name = "g1".into();
    other.observations[0].size = 1781;
    let other_id = write_checkpoint(
        &f.store,
        1,
        &[("env_spec.pb", &other.encode_to_vec()), ("policy.safetensors", &policy)],
    );
    let no_spec_id = write_checkpoint(&f.store, 2, &[("policy.safetensors", &policy)]);
    let out = f.dir.path().join("out");

    let error = f.pull(TOKEN, CheckpointChoice::Id(other_id), &out).unwrap_err();
    let text = error.to_string();
    assert!(matches!(error, PullError::EnvSpecMismatch { .. }), "{text}");
    assert!(text.contains("robot_name: \"g1\" != \"h1\""), "{text}");
    assert!(text.contains("1781 != 1782"), "{text}");

    let error = f.pull(TOKEN, CheckpointChoice::Id(no_spec_id), &out).unwrap_err();
    assert!(
        matches!(
            error,
            PullError::MissingFile {
                file: "env_spec.pb",
                ..
            }
        ),
        "{error}"
    );

    let error = f.pull(TOKEN, CheckpointChoice::Id("nope".into()), &out).unwrap_err();
    assert!(error.to_string().contains("has no checkpoint 'nope'"), "{error}");

    let error = f.pull("wrong-token", CheckpointChoice::Latest, &out).unwrap_err();
    assert!(
        matches!(
            error,
            PullError::Rpc {
                code: tonic::Code::Unauthenticated,
                ..
            }
        ),
        "{error}"
    );
    assert!(!out.exists(), "a refused pull writes nothing");
}
