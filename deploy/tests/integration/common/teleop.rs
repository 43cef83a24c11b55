//! A teleoperation service served on 127.0.0.1:0 and a client streaming to it.

use hover_deploy::teleop::{CommandFrame, StreamSummary, TeleopClient, TeleopService};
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

pub fn serve_on_loopback(service: TeleopService) -> TeleopStream {
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(1)
        .enable_all()
        .build()
        .unwrap();
    let listener = runtime.block_on(tokio::net::TcpListener::bind("127.0.0.1:0")).unwrap();
    let address = listener.local_addr().unwrap();
    runtime.spawn(
        tonic::transport::Server::builder()
            .add_service(service.into_server())
            .serve_with_incoming(TcpListenerStream::new(listener)),
    );
    let (frames, receiver) = mpsc::channel::<CommandFrame>(8);
    let call = runtime.spawn(async move {
        let mut client = TeleopClient::connect(format!("http://{address}")).await.unwrap();
        client
            .stream_commands(ReceiverStream::new(receiver))
            .await
            .unwrap()
            .into_inner()
    });
    TeleopStream { runtime, frames, call }
}
