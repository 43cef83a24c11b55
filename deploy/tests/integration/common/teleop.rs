//! A teleoperation service served on 127.0.0.1:0 (with a bearer token) and a client streaming to it.

use hover_deploy::teleop::{CommandFrame, StreamSummary, TeleopClient, TeleopService};
use hover_proto::auth::AttachBearer;
use tokio::runtime::Runtime;
use tokio::sync::mpsc;
use tokio::task::JoinHandle;
use tokio_stream::wrappers::{ReceiverStream, TcpListenerStream};

/// The served stream: frames sent here reach the service; the call ends with the server's summary once
/// the sender is dropped.
pub struct TeleopStream {
    pub runtime: Runtime,
    pub frames: mpsc::Sender<CommandFrame>,
    pub call: JoinHandle<StreamSummary>,
}

impl TeleopStream {
    pub fn send(&self, frame: CommandFrame) {
        self.runtime.block_on(self.frames.send(frame)).unwrap();
    }
}

/// The token the served stream asks for.
pub const TOKEN: &str = "teleop-test-token";

/// Serves `service` on loopback and opens a stream to it with the right token.
pub fn serve_on_loopback(service: TeleopService) -> TeleopStream {
    serve_on_loopback_with(service, Some(TOKEN)).0
}

/// Serves `service` on loopback and opens a stream presenting `token` (none: no authorization
/// metadata); also returns the call's result, which carries the server's refusal.
pub fn serve_on_loopback_with(
    service: TeleopService,
    token: Option<&str>,
) -> (
    TeleopStream,
    tokio::sync::oneshot::Receiver<Result<StreamSummary, tonic::Status>>,
) {
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(1)
        .enable_all()
        .build()
        .unwrap();
    let listener = runtime.block_on(tokio::net::TcpListener::bind("127.0.0.1:0")).unwrap();
    let address = listener.local_addr().unwrap();
    runtime.spawn(
        tonic::transport::Server::builder()
            .add_service(service.into_server(TOKEN).unwrap())
            .serve_with_incoming(TcpListenerStream::new(listener)),
    );
    let (frames, receiver) = mpsc::channel::<CommandFrame>(8);
    let (result_tx, result_rx) = tokio::sync::oneshot::channel();
    let bearer = token.map(|t| AttachBearer::new(t).unwrap());
    let call = runtime.spawn(async move {
        let channel = tonic::transport::Endpoint::from_shared(format!("http://{address}"))
            .unwrap()
            .connect()
            .await
            .unwrap();
        let result = match bearer {
            Some(bearer) => {
                TeleopClient::with_interceptor(channel, bearer)
                    .stream_commands(ReceiverStream::new(receiver))
                    .await
            }
            None => {
                TeleopClient::new(channel)
                    .stream_commands(ReceiverStream::new(receiver))
                    .await
            }
        };
        let summary = result.as_ref().map(|r| *r.get_ref()).unwrap_or_default();
        let _ = result_tx.send(result.map(|r| r.into_inner()));
        summary
    });
    (TeleopStream { runtime, frames, call }, result_rx)
}
