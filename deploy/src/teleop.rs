//! The teleoperation command stream: a gRPC service (`proto/teleop.proto`, `hover.teleop.v1.Teleop`) that
//! takes streamed command elements by name and hands them to the control loop as a [`CommandSource`].
//!
//! The server stamps every update with the loop's clock on arrival, so the client's clock need not agree
//! with the robot's; the loop's [`crate::command_source::CommandBuffer`] then masks out an element whose
//! updates stop. A malformed update (unknown name, wrong width, non-finite value) is counted and dropped;
//! it never ends the stream.
//!
//! Like every other server of the project, the stream refuses a call without the bearer token
//! ([`TeleopService::into_server`]). The inbox holds at most [`INBOX_CAPACITY`] samples: when the loop
//! falls behind, the oldest are dropped (the newest command is the one that matters) and counted.

use std::collections::VecDeque;
use std::convert::Infallible;
use std::sync::{Arc, Mutex};

use hover_proto::auth::{RequireBearer, TokenError};
use tonic::service::interceptor::InterceptedService;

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

/// At most this many samples wait for the loop (about 5 s of a 90 Hz headset streaming its head and
/// hands); beyond it the oldest are dropped.
pub const INBOX_CAPACITY: usize = 2048;

/// Updates received and not yet taken by the loop, and how many were dropped because it was full.
#[derive(Default)]
struct Waiting {
    samples: VecDeque<ElementSample>,
    dropped: u64,
}

type Inbox = Arc<Mutex<Waiting>>;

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

    /// The gRPC server, refusing every call that does not carry `token` as its bearer token.
    pub fn into_server(
        self,
        token: &str,
    ) -> Result<InterceptedService<TeleopServer<TeleopService>, RequireBearer>, TokenError> {
        Ok(TeleopServer::with_interceptor(self, RequireBearer::new(token)?))
    }

    /// Samples dropped so far, over every stream, because the loop had not taken them before the inbox
    /// filled.
    pub fn dropped(&self) -> u64 {
        self.inbox
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner())
            .dropped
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
            let mut inbox = self
                .inbox
                .lock()
                .map_err(|_| Status::internal("the command inbox was poisoned by a panicked reader"))?;
            for sample in samples {
                if inbox.samples.len() == INBOX_CAPACITY {
                    inbox.samples.pop_front();
                    inbox.dropped += 1;
                    summary.elements_dropped += 1;
                }
                inbox.samples.push_back(sample);
            }
        }
        Ok(Response::new(summary))
    }
}

impl CommandSource for TeleopSource {
    type Error = Infallible;

    fn poll(&mut self, _now: f64, out: &mut Vec<ElementSample>) -> Result<(), Infallible> {
        // A poisoned lock still holds valid samples: a panicking server task cannot leave half a sample.
        let mut inbox = self.inbox.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
        out.extend(inbox.samples.drain(..));
        Ok(())
    }
}
