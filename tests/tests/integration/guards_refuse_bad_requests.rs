//! Against running role processes: requests without the token are refused, oversized and malformed
//! messages are refused with clear errors, a stale-policy chunk and a malformed one are counted, and an actor
//! with a mismatched environment spec is refused at registration.

use std::time::Duration;

use hover_proto::auth::AttachBearer;
use hover_proto::limits::MessageLimits;
use hover_proto::transport;
use hover_proto::{RegisterRequest, Role, StatusRequest};
use hover_tests::{oracle_chunk, phase_name, tiny_env_spec, wait_for, LocalRun, TINY_CONFIG, TOKEN};
use tonic::Code;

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
    let mut other = tiny_env_spec();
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
            env_spec: Some(tiny_env_spec()),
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
    let spec = tiny_env_spec();
    let mut malformed = oracle_chunk(&spec, "guard-test", 0, epoch);
    malformed.actions = None;
    malformed.sequence = 0;
    let mut stale = oracle_chunk(&spec, "guard-test", 1, epoch);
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

    // Counted: the learner reports the dropped chunk and the refused one in its heartbeats.
    let counted = tokio::task::spawn_blocking(move || {
        wait_for(&address, Duration::from_secs(10), |s| {
            s.participants.iter().any(|p| {
                p.role() == Role::Learner
                    && p.stats.as_ref().is_some_and(|st| {
                        st.chunks_dropped >= 1 && st.gauges.get("refused_malformed_chunks").is_some_and(|&n| n >= 1.0)
                    })
            })
        })
    })
    .await
    .unwrap();
    assert!(
        counted.is_some(),
        "the stale and the malformed chunk were not both counted{}",
        run.logs_text()
    );
}
