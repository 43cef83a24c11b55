//! Building servers and clients with the guards applied: message size limits on both sides, bearer
//! authentication on every call, optional TLS.

use std::time::Duration;

use tonic::service::interceptor::InterceptedService;
use tonic::transport::server::TcpIncoming;
use tonic::transport::{Channel, Endpoint, Server};

use crate::auth::{AttachBearer, RequireBearer};
use crate::limits::MessageLimits;
use crate::tls::{error_chain, is_https, TlsError};
pub use crate::tls::{ClientTls, ServerTls};
use crate::v1::coordinator_client::CoordinatorClient;
use crate::v1::coordinator_server::{Coordinator, CoordinatorServer};
use crate::v1::learner_client::LearnerClient;
use crate::v1::learner_server::{Learner, LearnerServer};

/// Default time allowed to establish a connection.
pub const DEFAULT_CONNECT_TIMEOUT: Duration = Duration::from_secs(10);

/// A server or client that could not be set up or connect.
#[derive(Debug, thiserror::Error)]
pub enum TransportError {
    #[error("endpoint {endpoint:?}: {source}")]
    Endpoint {
        endpoint: String,
        source: tonic::transport::Error,
    },
    #[error("TLS configuration: {}", error_chain(.0))]
    Tls(tonic::transport::Error),
    #[error(transparent)]
    Settings(#[from] TlsError),
    #[error("connecting to {endpoint}: {detail}{hint}")]
    Connect {
        endpoint: String,
        detail: String,
        hint: &'static str,
    },
}

impl TransportError {
    /// Settings that no retry can fix (a bad file, TLS asked for on an `http://` address).
    pub fn is_settings(&self) -> bool {
        matches!(self, TransportError::Settings(_))
    }
}

/// A server builder, with TLS when `tls` is given.
pub fn server_builder(tls: Option<&ServerTls>) -> Result<Server, TransportError> {
    match tls {
        None => Ok(Server::builder()),
        Some(tls) => tls.builder().map_err(TransportError::Tls),
    }
}

/// The connections `listener` accepts, with Nagle's algorithm off as the clients have it: with it on, a
/// small reply (an ack, a policy announcement) written behind a large one waits for the peer's delayed
/// ACK, up to 40 ms on Linux, once per exchange.
pub fn incoming(listener: tokio::net::TcpListener) -> TcpIncoming {
    TcpIncoming::from(listener).with_nodelay(Some(true))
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

/// Connects to `endpoint`: `http://HOST:PORT` in plain text, `https://HOST:PORT` with TLS, trusting
/// `tls`'s CA (the webpki roots without one). `None` is [`ClientTls::default`].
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
    if let Some(config) = tls.cloned().unwrap_or_default().config_for(endpoint)? {
        builder = builder.tls_config(config).map_err(TransportError::Tls)?;
    }
    builder.connect().await.map_err(|source| {
        let detail = error_chain(&source);
        TransportError::Connect {
            endpoint: endpoint.to_string(),
            hint: connect_hint(endpoint, &detail),
            detail,
        }
    })
}

/// What to change when a connection fails for a TLS reason.
fn connect_hint(endpoint: &str, detail: &str) -> &'static str {
    if !is_https(endpoint) {
        return "";
    }
    if detail.contains("certificate") || detail.contains("Certificate") {
        "; the server's certificate is not trusted for this address: pass the CA that signed it with \
         --tls-ca (HOVER_TLS_CA), or the name it carries with --tls-domain (HOVER_TLS_DOMAIN)"
    } else if detail.contains("corrupt message") || detail.contains("InvalidContentType") {
        "; the server does not speak TLS: use an http:// address"
    } else {
        ""
    }
}

/// A hint for a call that failed on an `http://` address with an error a TLS server causes when it is
/// spoken to in plain text (it drops the connection).
pub fn plaintext_hint(endpoint: &str, status: &tonic::Status) -> &'static str {
    let dropped = matches!(
        status.code(),
        tonic::Code::Unavailable | tonic::Code::Unknown | tonic::Code::Internal | tonic::Code::Cancelled
    );
    if dropped && !is_https(endpoint) {
        " (if the server uses TLS, use an https:// address and --tls-ca)"
    } else {
        ""
    }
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

#[cfg(test)]
mod tests {
    use tokio_stream::StreamExt;

    use super::incoming;

    #[tokio::test]
    async fn regression_accepted_connections_have_nagle_off() {
        let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
        let address = listener.local_addr().unwrap();
        let mut accepted = incoming(listener);
        let _client = tokio::net::TcpStream::connect(address).await.unwrap();
        let server_side = accepted.next().await.expect("a connection").expect("accepted");
        assert!(
            server_side.nodelay().unwrap(),
            "the server's side of a connection delays small writes"
        );
    }
}
