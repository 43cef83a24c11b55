//! Against running role processes: requests without the token are refused, oversized and malformed
//! messages are refused with clear errors, a stale-policy chunk is dropped and counted, and an actor
//! with a mismatched environment spec is refused at registration.

use std::time::Duration;

use hover_actor::role::{env_spec, RolloutConfig};
use hover_core::robot::RobotModel;
use hover_proto::auth::AttachBearer;
use hover_proto::limits::MessageLimits;
use hover_proto::transport;
use hover_proto::{EnvSpec, RegisterRequest, Role, StatusRequest, Tensor, TrajectoryChunk};
use hover_tests::{phase_name, wait_for, LocalRun, TINY_CONFIG, TOKEN};
use tonic::Code;

fn spec() -> EnvSpec {
    let config = RolloutConfig::from_toml(TINY_CONFIG).unwrap();
    env_spec(&RobotModel::h1(), &config.env).unwrap()
}

/// A well-formed oracle chunk of zeros (T = 4, N = 1) from `version`.
fn chunk(spec: &EnvSpec, version: u64, epoch: u64) -> TrajectoryChunk {
    let (t, n, a) = (4u32, 1u32, spec.action_size);
    let zeros = |name: &str, shape: &[u32]| {
        Tensor::from_f32(name, shape, &vec![0.0; shape.iter().product::<u32>() as usize]).unwrap()
    };
    let ones = |name: &str, shape: &[u32]| {
        Tensor::from_f32(name, shape, &vec![1.0; shape.iter().product::<u32>() as usize]).unwrap()
    };
    let size = |name: &str| spec.observation(name).unwrap().size;
    TrajectoryChunk {
        actor_id: "guard-test".into(),
        policy_version: version,
        epoch,
        steps: t,
        envs: n,
        observations: vec![
            zeros("teacher", &[t, n, size("teacher")]),
            zeros("critic", &[t, n, size("critic")]),
        ],
        bootstrap_observations: vec![
            zeros("teacher", &[n, size("teacher")]),
            zeros("critic", &[n, size("critic")]),
        ],
        actions: Some(zeros("actions", &[t, n, a])),
        log_probs: Some(zeros("log_probs", &[t, n])),
        action_means: Some(zeros("action_means", &[t, n, a])),
        action_stds: Some(ones("action_stds", &[t, n, a])),
        rewards: Some(zeros("rewards", &[t, n])),
        terminated: vec![0; (t * n) as usize].into(),
        truncated: vec![0; (t * n) as usize].into(),
        final_observations: vec![zeros("critic", &[0, size("critic")])],
        ..Default::default()
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn running_roles_refuse_bad_requests_with_clear_errors() {
    let run = LocalRun::new(TINY_CONFIG);
    let _coordinator = run.coordinator();
    let _learner = run.learner();
    let address = run.address();
    let learner_address = format!("http://127.0.0.1:{}", run.learner_port);
    let ready = tokio::task::spawn_blocking({
        let address = address.clone();
        move || {
            wait_for(&address, Duration::from_secs(60), |s| {
                phase_name(s) == "oracle" && s.participants.iter().any(|p| p.role() == Role::Learner && p.alive)
            })
        }
    })
    .await
    .unwrap();
    let ready = ready.unwrap_or_else(|| panic!("the learner did not join{}", run.logs_text()));
    let epoch = ready.run.unwrap().epoch;

    let limits = MessageLimits::symmetric(16 * 1024 * 1024).unwrap();
    let channel = transport::connect(&address, None, Duration::from_secs(5))
        .await
        .unwrap();

    // No token, and a wrong one.
    let mut bare = hover_proto::coordinator_client::CoordinatorClient::new(channel.clone());
    let refused = bare.status(StatusRequest {}).await.unwrap_err();
    assert_eq!(refused.code(), Code::Unauthenticated, "{refused:?}");
    let mut wrong = transport::coordinator_client(channel.clone(), AttachBearer::new("not-the-token").unwrap(), limits);
    assert_eq!(
        wrong.status(StatusRequest {}).await.unwrap_err().code(),
        Code::Unauthenticated
    );

    let mut client = transport::coordinator_client(channel, AttachBearer::new(TOKEN).unwrap(), limits);
    // A mismatched spec: another robot name and one action fewer; the refusal names both fields.
    let mut other = spec();
    other.robot_name = "g1".into();
    other.action_size -= 1;
    let refused = client
        .register(RegisterRequest {
            role: Role::Actor as i32,
            instance_id: "mismatched".into(),
            env_spec: Some(other),
            advertise_address: String::new(),
        })
        .await
        .unwrap_err();
    assert_eq!(refused.code(), Code::FailedPrecondition, "{refused:?}");
    assert!(
        refused.message().contains("robot_name") && refused.message().contains("action_size"),
        "{}",
        refused.message()
    );

    // Oversized: a 5 MiB instance id against the coordinator's 4 MiB limit.
    let oversized = client
        .register(RegisterRequest {
            role: Role::Actor as i32,
            instance_id: "x".repeat(5 * 1024 * 1024),
            env_spec: Some(spec()),
            advertise_address: String::new(),
        })
        .await
        .unwrap_err();
    assert!(
        matches!(oversized.code(), Code::OutOfRange | Code::ResourceExhausted),
        "{oversized:?}"
    );
    assert!(oversized.message().contains("too large"), "{}", oversized.message());

    // Malformed and stale chunks to the learner: each answered by a refusing ack with its reason.
    let channel = transport::connect(&learner_address, None, Duration::from_secs(5))
        .await
        .unwrap();
    let mut learner = transport::learner_client(channel, AttachBearer::new(TOKEN).unwrap(), limits);
    let spec = spec();
    let mut malformed = chunk(&spec, 0, epoch);
    malformed.actions = None;
    malformed.sequence = 0;
    let mut stale = chunk(&spec, 1, epoch);
    stale.sequence = 1;
    let (tx, rx) = tokio::sync::mpsc::channel(4);
    let mut acks = learner
        .push_trajectories(tokio_stream::wrappers::ReceiverStream::new(rx))
        .await
        .unwrap()
        .into_inner();
    tx.send(malformed).await.unwrap();
    let ack = acks.message().await.unwrap().unwrap();
    assert!(!ack.accepted && !ack.stale, "{ack:?}");
    assert!(ack.reason.contains("actions: missing"), "{}", ack.reason);
    tx.send(stale).await.unwrap();
    let ack = acks.message().await.unwrap().unwrap();
    assert!(!ack.accepted && ack.stale, "{ack:?}");
    assert!(ack.reason.contains("policy version 1 is stale"), "{}", ack.reason);

    // Counted: the learner reports the dropped chunk in its heartbeats.
    let counted = tokio::task::spawn_blocking(move || {
        wait_for(&address, Duration::from_secs(10), |s| {
            s.participants
                .iter()
                .any(|p| p.role() == Role::Learner && p.stats.as_ref().is_some_and(|st| st.chunks_dropped >= 1))
        })
    })
    .await
    .unwrap();
    assert!(counted.is_some(), "the stale chunk was not counted{}", run.logs_text());
}
