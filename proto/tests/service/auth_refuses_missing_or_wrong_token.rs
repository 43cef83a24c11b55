use hover_proto::auth::AttachBearer;
use hover_proto::coordinator_client::CoordinatorClient;
use hover_proto::limits::MessageLimits;
use hover_proto::{transport, StatusRequest};
use tonic::Code;

use crate::common::{channel, coordinator, serve_default};

#[tokio::test]
async fn request_without_token_is_unauthenticated() {
    let address = serve_default().await;
    let mut client = CoordinatorClient::new(channel(address).await);
    let status = client.status(StatusRequest {}).await.unwrap_err();
    assert_eq!(status.code(), Code::Unauthenticated);
    assert!(status.message().contains("missing"), "{}", status.message());
}

#[tokio::test]
async fn request_with_wrong_token_is_unauthenticated() {
    let address = serve_default().await;
    let wrong = AttachBearer::new("not-the-token").unwrap();
    let mut client = transport::coordinator_client(channel(address).await, wrong, MessageLimits::default());
    let status = client.status(StatusRequest {}).await.unwrap_err();
    assert_eq!(status.code(), Code::Unauthenticated);
    assert_eq!(status.message(), "invalid bearer token");
}

#[tokio::test]
async fn streaming_call_with_wrong_token_is_unauthenticated() {
    let address = serve_default().await;
    let wrong = AttachBearer::new("not-the-token").unwrap();
    let mut client = transport::learner_client(channel(address).await, wrong, MessageLimits::default());
    let status = client.push_trajectories(tokio_stream::empty()).await.unwrap_err();
    assert_eq!(status.code(), Code::Unauthenticated);
}

#[tokio::test]
async fn request_with_the_token_is_served() {
    let address = serve_default().await;
    let mut client = coordinator(address, MessageLimits::default()).await;
    assert!(client.status(StatusRequest {}).await.is_ok());
}
