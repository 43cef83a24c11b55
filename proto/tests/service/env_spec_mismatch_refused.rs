use hover_proto::limits::MessageLimits;
use hover_proto::RegisterRequest;
use tonic::Code;

use crate::common::{coordinator, register_request, serve_default, spec};

#[tokio::test]
async fn matching_spec_registers() {
    let mut client = coordinator(serve_default().await, MessageLimits::default()).await;
    let reply = client.register(register_request(spec())).await.unwrap().into_inner();
    assert_eq!(reply.assigned_id, "actor-host-1");
}

#[tokio::test]
async fn mismatched_spec_is_refused_naming_each_difference() {
    let mut client = coordinator(serve_default().await, MessageLimits::default()).await;
    let mut theirs = spec();
    theirs.joint_names[2] = "left_knee".to_string();
    theirs.observations[0].size = 9;
    theirs.config_hash = "cfg-2".to_string();
    let status = client.register(register_request(theirs)).await.unwrap_err();
    assert_eq!(status.code(), Code::FailedPrecondition);
    let message = status.message();
    for expected in [
        "joint_names[2]: \"left_hip_pitch\" != \"left_knee\"",
        "observations[\"student\"].size: 8 != 9",
        "config_hash: \"cfg-1\" != \"cfg-2\"",
    ] {
        assert!(message.contains(expected), "{expected:?} not in {message:?}");
    }
}

#[tokio::test]
async fn registration_without_spec_is_refused() {
    let mut client = coordinator(serve_default().await, MessageLimits::default()).await;
    let request = RegisterRequest {
        env_spec: None,
        ..register_request(spec())
    };
    let status = client.register(request).await.unwrap_err();
    assert_eq!(status.code(), Code::InvalidArgument);
    assert!(status.message().contains("env_spec"), "{}", status.message());
}
