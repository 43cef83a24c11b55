use hover_proto::limits::{ensure_fits, MessageLimits, MIN_MESSAGE_BYTES};
use hover_proto::StatusRequest;
use tonic::Code;

use crate::common::{coordinator, register_request, serve, spec, TestCoordinator};

const SMALL: usize = 64 * 1024;

#[tokio::test]
async fn request_over_the_server_limit_is_refused() {
    let server_limits = MessageLimits::symmetric(SMALL).unwrap();
    let address = serve(TestCoordinator::new(server_limits), server_limits, None).await;
    let mut client = coordinator(address, MessageLimits::default()).await;
    let mut oversized = spec();
    oversized.config_hash = "h".repeat(SMALL + 1);
    let status = client.register(register_request(oversized)).await.unwrap_err();
    assert_eq!(status.code(), Code::OutOfRange, "{status:?}");
    assert!(status.message().contains("too large"), "{}", status.message());
}

#[tokio::test]
async fn request_over_the_client_limit_is_not_sent() {
    let limits = MessageLimits::default();
    let address = serve(TestCoordinator::new(limits), limits, None).await;
    let client_limits = MessageLimits::symmetric(MIN_MESSAGE_BYTES).unwrap();
    let mut client = coordinator(address, client_limits).await;
    let mut oversized = spec();
    oversized.config_hash = "h".repeat(MIN_MESSAGE_BYTES + 1);
    let request = register_request(oversized);

    let refusal = ensure_fits("RegisterRequest", &request, &client_limits).unwrap_err();
    assert_eq!(refusal.code(), Code::OutOfRange);
    assert!(
        refusal.message().starts_with("RegisterRequest: message of "),
        "{}",
        refusal.message()
    );
    assert!(
        refusal.message().contains("too large for the limit of 32768 bytes"),
        "{}",
        refusal.message()
    );

    // tonic's own encoder refuses it too, though only as an HTTP/2 stream reset.
    let status = client.register(request).await.unwrap_err();
    assert_eq!(status.code(), Code::Internal, "{status}");
    assert!(status.message().contains("h2 protocol error"), "{status}");
}

#[tokio::test]
async fn response_over_the_client_limit_is_refused() {
    let server_limits = MessageLimits::default();
    let coordinator_service = TestCoordinator {
        status_padding: SMALL + 1,
        ..TestCoordinator::new(server_limits)
    };
    let address = serve(coordinator_service, server_limits, None).await;
    let mut client = coordinator(address, MessageLimits::symmetric(SMALL).unwrap()).await;
    let status = client.status(StatusRequest {}).await.unwrap_err();
    assert_eq!(status.code(), Code::OutOfRange, "{status:?}");
    assert!(status.message().contains("too large"), "{}", status.message());
}

#[tokio::test]
async fn response_over_the_server_limit_is_not_sent() {
    let server_limits = MessageLimits::symmetric(SMALL).unwrap();
    let coordinator_service = TestCoordinator {
        status_padding: SMALL + 1,
        ..TestCoordinator::new(server_limits)
    };
    let address = serve(coordinator_service, server_limits, None).await;
    let mut client = coordinator(address, MessageLimits::default()).await;
    let status = client.status(StatusRequest {}).await.unwrap_err();
    assert_eq!(status.code(), Code::OutOfRange, "{status:?}");
    assert!(status.message().contains("too large"), "{}", status.message());
}
