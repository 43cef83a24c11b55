//! The learner's gRPC service: trajectory intake (validation, epoch and policy-lag checks, credit) and
//! policy publishing.

use std::collections::{HashSet, VecDeque};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

use bytes::Bytes;
use hover_proto::learner_server::Learner;
use hover_proto::limits::MessageLimits;
use hover_proto::trajectory::{chunk_digest, validate_trajectory_chunk, TrajectoryRequirements};
use hover_proto::transfer::{sha256_hex, split};
use hover_proto::{
    EnvSpec, GetPolicyRequest, PolicyAnnouncement, PolicyChunk, PolicyHeader, TrajectoryAck, TrajectoryChunk,
    WatchPolicyRequest,
};
use tokio::sync::{mpsc, watch};
use tokio_stream::wrappers::{ReceiverStream, WatchStream};
use tokio_stream::StreamExt;
use tonic::codegen::BoxStream;
use tonic::{Request, Response, Status, Streaming};

/// Chunks each actor may have in flight.
pub const CREDIT: u32 = 2;

/// One published version of the acting policy.
#[derive(Clone, Debug)]
pub struct Published {
    pub version: u64,
    pub network: String,
    pub iteration: u64,
    pub safetensors: Bytes,
}

/// What the intake accepts now: set by the training loop at each phase start.
#[derive(Clone, Debug, Default)]
pub struct IntakeRules {
    pub epoch: u64,
    pub steps: u32,
    pub requirements: TrajectoryRequirements,
    /// Accepts chunks of versions `latest − max_policy_lag ..= latest`.
    pub max_policy_lag: u64,
    /// No phase is training: every chunk is refused.
    pub closed: bool,
}

/// Counters of the intake, read by the training loop and heartbeats.
#[derive(Debug, Default)]
pub struct IntakeCounters {
    pub accepted: AtomicU64,
    pub stale: AtomicU64,
    pub malformed: AtomicU64,
    pub wrong_epoch: AtomicU64,
    /// Chunks refused because the same rollout was accepted before.
    pub duplicate: AtomicU64,
}

/// The digests of the newest accepted chunks: an actor that registers again (after losing the
/// coordinator) rebuilds its environments from the same seeds and can send, for the version it was
/// acting with, the very rollout it sent before; the learner must not train on it twice.
#[derive(Debug, Default)]
pub struct RecentChunks {
    order: VecDeque<String>,
    seen: HashSet<String>,
}

impl RecentChunks {
    /// How many digests are remembered: far more chunks than an update takes.
    pub const CAPACITY: usize = 4096;

    /// Records `digest`; false when it is already there.
    pub fn insert(&mut self, digest: String) -> bool {
        if self.seen.contains(&digest) {
            return false;
        }
        if self.order.len() == Self::CAPACITY {
            if let Some(oldest) = self.order.pop_front() {
                self.seen.remove(&oldest);
            }
        }
        self.seen.insert(digest.clone());
        self.order.push_back(digest);
        true
    }
}

/// State shared by the service and the training loop.
pub struct Shared {
    pub spec: EnvSpec,
    pub limits: MessageLimits,
    pub rules: Mutex<IntakeRules>,
    pub policy: watch::Sender<Option<Published>>,
    pub counters: IntakeCounters,
    pub recent: Mutex<RecentChunks>,
    pub chunks: mpsc::Sender<TrajectoryChunk>,
}

impl Shared {
    pub fn latest_version(&self) -> u64 {
        self.policy.borrow().as_ref().map_or(0, |p| p.version)
    }

    /// Why `chunk` cannot be used now; `Ok` when it can. The bool of the error says "stale".
    pub fn judge(&self, chunk: &TrajectoryChunk) -> Result<(), (bool, String)> {
        let rules = self.rules.lock().expect("rules lock").clone();
        if rules.closed {
            return Err((false, "no training phase is running".into()));
        }
        if chunk.epoch != rules.epoch {
            self.counters.wrong_epoch.fetch_add(1, Ordering::Relaxed);
            return Err((
                true,
                format!("epoch {} is not the run's epoch {}", chunk.epoch, rules.epoch),
            ));
        }
        if let Err(error) = validate_trajectory_chunk(chunk, &self.spec, &rules.requirements) {
            self.counters.malformed.fetch_add(1, Ordering::Relaxed);
            return Err((false, error.to_string()));
        }
        if chunk.steps != rules.steps {
            self.counters.malformed.fetch_add(1, Ordering::Relaxed);
            return Err((
                false,
                format!("steps: {} but the run uses {} per chunk", chunk.steps, rules.steps),
            ));
        }
        let latest = self.latest_version();
        if is_stale(chunk.policy_version, latest, rules.max_policy_lag) {
            self.counters.stale.fetch_add(1, Ordering::Relaxed);
            return Err((
                true,
                format!(
                    "policy version {} is stale (latest {latest}, lag bound {})",
                    chunk.policy_version, rules.max_policy_lag
                ),
            ));
        }
        let digest = chunk_digest(chunk);
        if !self.recent.lock().expect("recent chunks lock").insert(digest.clone()) {
            self.counters.duplicate.fetch_add(1, Ordering::Relaxed);
            return Err((
                false,
                format!("chunk {digest} (sequence {}) was received before", chunk.sequence),
            ));
        }
        Ok(())
    }
}

/// A chunk from a version older than `latest − max_lag`, or from a version the learner never published
/// (a learner that restarted from an earlier checkpoint), is stale.
pub fn is_stale(version: u64, latest: u64, max_lag: u64) -> bool {
    version > latest || latest - version > max_lag
}

#[derive(Clone)]
pub struct LearnerService {
    pub shared: Arc<Shared>,
}

#[tonic::async_trait]
impl Learner for LearnerService {
    async fn push_trajectories(
        &self,
        request: Request<Streaming<TrajectoryChunk>>,
    ) -> Result<Response<BoxStream<TrajectoryAck>>, Status> {
        let mut incoming = request.into_inner();
        let shared = self.shared.clone();
        let (tx, rx) = mpsc::channel(CREDIT as usize + 1);
        tokio::spawn(async move {
            while let Some(message) = incoming.next().await {
                let chunk = match message {
                    Ok(chunk) => chunk,
                    Err(status) => {
                        let _ = tx.send(Err(status)).await;
                        return;
                    }
                };
                let sequence = chunk.sequence;
                let verdict = shared.judge(&chunk);
                let accepted = verdict.is_ok();
                if accepted {
                    // Waiting here for room in the training loop's queue delays the ack: backpressure.
                    if shared.chunks.send(chunk).await.is_err() {
                        return;
                    }
                    shared.counters.accepted.fetch_add(1, Ordering::Relaxed);
                }
                let (stale, reason) = verdict.err().unwrap_or_default();
                let ack = TrajectoryAck {
                    sequence,
                    accepted,
                    reason,
                    stale,
                    credit: CREDIT,
                    latest_policy_version: shared.latest_version(),
                };
                if tx.send(Ok(ack)).await.is_err() {
                    return;
                }
            }
        });
        Ok(Response::new(Box::pin(ReceiverStream::new(rx))))
    }

    async fn get_policy(&self, request: Request<GetPolicyRequest>) -> Result<Response<BoxStream<PolicyChunk>>, Status> {
        let min_version = request.into_inner().min_version;
        let published = self
            .shared
            .policy
            .borrow()
            .clone()
            .ok_or_else(|| Status::unavailable("no policy published yet"))?;
        if published.version < min_version {
            return Err(Status::not_found(format!(
                "policy version {min_version} does not exist yet (latest {})",
                published.version
            )));
        }
        let header = PolicyHeader {
            version: published.version,
            network: published.network.clone(),
            iteration: published.iteration,
            total_size: published.safetensors.len() as u64,
        };
        let frames: Vec<PolicyChunk> =
            split(header, published.safetensors, self.shared.limits.chunk_payload_bytes()).collect();
        Ok(Response::new(Box::pin(tokio_stream::iter(frames.into_iter().map(Ok)))))
    }

    async fn watch_policy(
        &self,
        _: Request<WatchPolicyRequest>,
    ) -> Result<Response<BoxStream<PolicyAnnouncement>>, Status> {
        let stream = WatchStream::new(self.shared.policy.subscribe()).filter_map(|published| {
            published.map(|p| {
                Ok(PolicyAnnouncement {
                    version: p.version,
                    network: p.network.clone(),
                    iteration: p.iteration,
                    size: p.safetensors.len() as u64,
                    sha256: sha256_hex(&p.safetensors),
                })
            })
        });
        Ok(Response::new(Box::pin(stream)))
    }
}

#[cfg(test)]
mod tests {
    use super::{is_stale, RecentChunks};

    /// The chaos soak's `rollouts: 2 used twice`: an actor that lost the coordinator registered again,
    /// rolled out its version's rollout once more from the same seeds, and the learner trained on it in
    /// the next update too (at policy lag 1).
    #[test]
    fn regression_a_rollout_received_twice_is_refused_the_second_time() {
        let mut recent = RecentChunks::default();
        assert!(recent.insert("e3b490d0d1907151".into()));
        assert!(recent.insert("f9617957259eaf2d".into()));
        assert!(!recent.insert("e3b490d0d1907151".into()));
    }

    #[test]
    fn the_recent_chunks_forget_the_oldest_beyond_their_capacity() {
        let mut recent = RecentChunks::default();
        for i in 0..=RecentChunks::CAPACITY {
            assert!(recent.insert(i.to_string()));
        }
        assert!(recent.insert("0".into()), "the oldest was forgotten");
        assert!(!recent.insert(RecentChunks::CAPACITY.to_string()));
    }

    #[test]
    fn versions_outside_the_lag_bound_are_stale() {
        assert!(!is_stale(5, 5, 0));
        assert!(!is_stale(4, 5, 1));
        assert!(is_stale(3, 5, 1));
        assert!(is_stale(6, 5, 1), "a version from before a learner restart");
    }
}
