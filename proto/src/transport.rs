//! Building servers and clients with the guards applied: message size limits on both sides, bearer
//! authentication on every call, optional TLS.

use std::time::Duration;

use tonic::service::interceptor::InterceptedService;
use tonic::transport::{Certificate, Channel, ClientTlsConfig, Endpoint, Identity, Server, ServerTlsConfig};

use crate::auth::{AttachBearer, RequireBearer};
use crate::limits::MessageLimits;
use crate::v1::coordinator_client::CoordinatorClient;
use crate::v1::coordinator_server::{Coordinator, CoordinatorServer};
use crate::v1::learner_client::LearnerClient;
use crate::v1::learner_server::{Learner, LearnerServer};

/// Default time allowed to establish a connection.
pub const DEFAULT_CONNECT_TIMEOUT: Duration = Duration::from_secs(10);

/// Server certificate and private key (PEM).
#[derive(Clone)]
pub struct ServerTls {
    pub cert_pem: Vec<u8>,
    pub key_pem: Vec<u8>,
}

/// The certificate authority a client trusts (PEM) and the name the server's certificate must carry.
#[derive(Debug, Clone)]
pub struct ClientTls {
    pub ca_pem: Vec<u8>,
    pub domain: String,
}

/// A server or client that could not be set up or connect.
#[derive(Debug, thiserror::Error)]
pub enum TransportError {
    #[error("endpoint {endpoint:?}: {source}")]
    Endpoint {
        endpoint: String,
        source: tonic::transport::Error,
    },
    #[error("TLS configuration: {0}")]
    Tls(tonic::transport::Error),
    #[error("connecting to {endpoint:?}: {source}")]
    Connect {
        endpoint: String,
        source: tonic::transport::Error,
    },
}

/// A server builder, with TLS when `tls` is given.
pub fn server_builder(tls: Option<&ServerTls>) -> Result<Server, TransportError> {
    let builder = Server::builder();
    match tls {
        None => Ok(builder),
        Some(tls) => {
            let identity = Identity::from_pem(&tls.cert_pem, &tls.key_pem);
            builder
                .tls_config(ServerTlsConfig::new().identity(identity))
                .map_err(TransportError::Tls)
        }
    }
}

/// The coordinator service behind size limits and bearer authentication.
pub fn coordinator_service<S: Coordinator>(
    service: S,
    auth: RequireBearer,
    limits: MessageLimits,
) -> InterceptedService<CoordinatorServer<S>, RequireBearer> {
    let server = CoordinatorServer::new(service)
        .max_decoding_message_size(limits.max_decoding())
        .max_encoding_message_size(limits.max_encoding());
    InterceptedService::new(server, auth)
}

/// The learner service behind size limits and bearer authentication.
pub fn learner_service<S: Learner>(
    service: S,
    auth: RequireBearer,
    limits: MessageLimits,
) -> InterceptedService<LearnerServer<S>, RequireBearer> {
    let server = LearnerServer::new(service)
        .max_decoding_message_size(limits.max_decoding())
        .max_encoding_message_size(limits.max_encoding());
    InterceptedService::new(server, auth)
}

/// A channel whose every request carries the bearer token.
pub type AuthChannel = InterceptedService<Channel, AttachBearer>;

/// Connects to `endpoint` (e.g. `http://127.0.0.1:50051`, or `https://...` with `tls`).
pub async fn connect(
    endpoint: &str,
    tls: Option<&ClientTls>,
    connect_timeout: Duration,
) -> Result<Channel, TransportError> {
    let error = |source| TransportError::Endpoint {
        endpoint: endpoint.to_string(),
        source,
    };
    let mut builder = Endpoint::from_shared(endpoint.to_string())
        .map_err(error)?
        .connect_timeout(connect_timeout);
    if let Some(tls) = tls {
        let config = ClientTlsConfig::new()
            .ca_certificate(Certificate::from_pem(&tls.ca_pem))
            .domain_name(&tls.domain);
        builder = builder.tls_config(config).map_err(TransportError::Tls)?;
    }
    builder.connect().await.map_err(|source| TransportError::Connect {
        endpoint: endpoint.to_string(),
        source,
    })
}

/// A coordinator client with the token attached and the size limits applied.
pub fn coordinator_client(
    channel: Channel,
    auth: AttachBearer,
    limits: MessageLimits,
) -> CoordinatorClient<AuthChannel> {
    CoordinatorClient::with_interceptor(channel, auth)
        .max_decoding_message_size(limits.max_decoding())
        .max_encoding_message_size(limits.max_encoding())
}

/// A learner client with the token attached and the size limits applied.
pub fn learner_client(channel: Channel, auth: AttachBearer, limits: MessageLimits) -> LearnerClient<AuthChannel> {
    LearnerClient::with_interceptor(channel, auth)
        .max_decoding_message_size(limits.max_decoding())
        .max_encoding_message_size(limits.max_encoding())
}
