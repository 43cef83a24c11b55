use std::time::Duration;

use hover_proto::auth::AttachBearer;
use hover_proto::limits::MessageLimits;
use hover_proto::transport::{self, ClientTls, ServerTls};
use hover_proto::StatusRequest;

use crate::common::{client_tls, serve, TestCoordinator, TOKEN};

struct SelfSigned {
    cert_pem: String,
    key_pem: String,
}

fn self_signed() -> SelfSigned {
    let certified = rcgen::generate_simple_self_signed(vec!["localhost".to_string()]).unwrap();
    SelfSigned {
        cert_pem: certified.cert.pem(),
        key_pem: certified.signing_key.serialize_pem(),
    }
}

async fn serve_tls(identity: &SelfSigned) -> std::net::SocketAddr {
    let limits = MessageLimits::default();
    let tls = ServerTls {
        cert_pem: identity.cert_pem.clone().into_bytes(),
        key_pem: identity.key_pem.clone().into_bytes(),
    };
    serve(TestCoordinator::new(limits), limits, Some(tls)).await
}

async fn status_over_tls(address: std::net::SocketAddr, tls: &ClientTls) -> Result<(), String> {
    let channel = transport::connect(&format!("https://{address}"), Some(tls), Duration::from_secs(5))
        .await
        .map_err(|error| error.to_string())?;
    let mut client =
        transport::coordinator_client(channel, AttachBearer::new(TOKEN).unwrap(), MessageLimits::default());
    client
        .status(StatusRequest {})
        .await
        .map(|_| ())
        .map_err(|status| status.to_string())
}

#[tokio::test]
async fn call_succeeds_with_the_servers_ca() {
    let identity = self_signed();
    let address = serve_tls(&identity).await;
    status_over_tls(address, &client_tls(&identity.cert_pem)).await.unwrap();
}

#[tokio::test]
async fn call_fails_with_another_ca() {
    let address = serve_tls(&self_signed()).await;
    let stranger = self_signed();
    let error = status_over_tls(address, &client_tls(&stranger.cert_pem))
        .await
        .unwrap_err();
    assert!(error.contains("invalid peer certificate"), "{error}");
    assert!(error.contains("--tls-ca"), "the error says what to pass: {error}");
}

#[tokio::test]
async fn plaintext_call_to_a_tls_server_fails() {
    let address = serve_tls(&self_signed()).await;
    let channel = transport::connect(&format!("http://{address}"), None, Duration::from_secs(5)).await;
    let outcome = match channel {
        Err(error) => Err(error.to_string()),
        Ok(channel) => {
            let mut client =
                transport::coordinator_client(channel, AttachBearer::new(TOKEN).unwrap(), MessageLimits::default());
            client
                .status(StatusRequest {})
                .await
                .map(|_| ())
                .map_err(|status| status.to_string())
        }
    };
    // Refused by the transport (the TLS server closes the plaintext connection), not by a handler.
    let error = outcome.unwrap_err();
    assert!(error.contains("transport error"), "{error}");
}
