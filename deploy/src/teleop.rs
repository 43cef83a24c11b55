//! The teleoperation command stream: a gRPC service (`proto/teleop.proto`, `hover.teleop.v1.Teleop`) that
//! takes streamed command elements by name and hands them to the control loop as a [`CommandSource`].
//!
//! The server stamps every update with the loop's clock on arrival, so the client's clock need not agree
//! with the robot's; the loop's [`crate::command_source::CommandBuffer`] then masks out an element whose
//! updates stop. A malformed update (unknown name, wrong width, non-finite value) is counted and dropped;
//! it never ends the stream.

use std::convert::Infallible;
use std::sync::{Arc, Mutex};

use tokio_stream::StreamExt;
use tonic::{Request, Response, Status, Streaming};

use crate::command_source::{CommandLayout, CommandSource, ElementSample};

/// The generated messages and service of `hover.teleop.v1`.
pub mod proto {
    tonic::include_proto!("hover.teleop.v1");
}

pub use proto::teleop_client::TeleopClient;
pub use proto::teleop_server::TeleopServer;
pub use proto::{CommandFrame, ElementUpdate, StreamSummary};

/// The loop's clock, in seconds, as the server reads it when an update arrives.
pub type Clock = Arc<dyn Fn() -> f64 + Send + Sync>;

/// Updates received and not yet taken by the loop.
type Inbox = Arc<Mutex<Vec<ElementSample>>>;

/// The gRPC side.
#[derive(Clone)]
pub struct TeleopService {
    layout: Arc<CommandLayout>,
    clock: Clock,
    inbox: Inbox,
}

/// The loop's side: each poll takes every update received since the last one.
pub struct TeleopSource {
    inbox: Inbox,
}

impl TeleopService {
    /// A service for `layout`'s elements and the source that reads what it receives.
    pub fn new(layout: CommandLayout, clock: Clock) -> (TeleopService, TeleopSource) {
        let inbox: Inbox = Arc::default();
        let service = TeleopService {
            layout: Arc::new(layout),
            clock,
            inbox: inbox.clone(),
        };
        (service, TeleopSource { inbox })
    }

    pub fn into_server(self) -> TeleopServer<TeleopService> {
        TeleopServer::new(self)
    }

    /// The sample an update becomes, or `None` when it is malformed.
    fn sample(&self, update: &ElementUpdate, now: f64) -> Option<ElementSample> {
        let element = self.layout.index_of(&update.name)?;
        let width = self.layout.elements()[element].width;
        if update.values.len() != width || !update.values.iter().all(|v| v.is_finite()) {
            return None;
        }
        Some(ElementSample {
            element,
            timestamp: now,
            values: update.values.clone(),
        })
    }
}

#[tonic::async_trait]
impl proto::teleop_server::Teleop for TeleopService {
    async fn stream_commands(
        &self,
        request: Request<Streaming<CommandFrame>>,
    ) -> Result<Response<StreamSummary>, Status> {
        let mut stream = request.into_inner();
        let mut summary = StreamSummary::default();
        while let Some(frame) = stream.next().await {
            let frame = frame?;
            summary.frames_received += 1;
            let now = (self.clock)();
            let samples: Vec<ElementSample> = frame.elements.iter().filter_map(|u| self.sample(u, now)).collect();
            summary.elements_applied += samples.len() as u64;
            summary.elements_rejected += (frame.elements.len() - samples.len()) as u64;
            self.inbox
                .lock()
                .map_err(|_| Status::internal("the command inbox was poisoned by a panicked reader"))?
                .extend(samples);
        }
        Ok(Response::new(summary))
    }
}

impl CommandSource for TeleopSource {
    type Error = Infallible;

    fn poll(&mut self, _now: f64, out: &mut Vec<ElementSample>) -> Result<(), Infallible> {
        // A poisoned lock still holds valid samples: a panicking server task cannot leave half a sample.
        let mut inbox = self.inbox.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
        out.append(&mut inbox);
        Ok(())
    }
}
