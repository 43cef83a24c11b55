//! The learner's calls to the coordinator: run config, registration, heartbeats, checkpoints.

use std::collections::HashMap;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use bytes::Bytes;
use hover_proto::coordinator_client::CoordinatorClient;
use hover_proto::limits::MessageLimits;
use hover_proto::transfer::{reassemble, sha256_hex, split, unpack_checkpoint_files};
use hover_proto::transport::AuthChannel;
use hover_proto::{
    CheckpointChunk, CheckpointFile, CheckpointHeader, CheckpointMeta, EnvSpec, HeartbeatRequest,
    ListCheckpointsRequest, ParticipantStats, PullCheckpointRequest, RegisterRequest, Role, RunState,
};
use tokio::sync::watch;

use super::RoleError;

/// Largest checkpoint the learner pulls (bytes).
const MAX_CHECKPOINT_BYTES: u64 = 4 * 1024 * 1024 * 1024;

pub type Client = CoordinatorClient<AuthChannel>;

fn rpc(call: &'static str) -> impl FnOnce(tonic::Status) -> RoleError {
    move |status| RoleError::Rpc { call, status }
}

/// Who this learner is, for (re-)registration.
#[derive(Clone, Debug)]
pub struct Identity {
    pub instance_id: String,
    pub spec: EnvSpec,
    pub advertise: String,
}

/// Registers; returns the assigned id, the run state and the heartbeat interval.
pub async fn register(client: &mut Client, who: &Identity) -> Result<(String, RunState, Duration), RoleError> {
    let reply = client
        .register(RegisterRequest {
            role: Role::Learner as i32,
            instance_id: who.instance_id.clone(),
            env_spec: Some(who.spec.clone()),
            advertise_address: who.advertise.clone(),
        })
        .await
        .map_err(|status| match status.code() {
            tonic::Code::FailedPrecondition | tonic::Code::Unauthenticated => {
                RoleError::Refused(status.message().to_string())
            }
            _ => RoleError::Rpc {
                call: "Register",
                status,
            },
        })?
        .into_inner();
    let interval = Duration::from_millis(u64::from(reply.heartbeat_interval_ms.max(50)));
    Ok((reply.assigned_id, reply.run.unwrap_or_default(), interval))
}

/// What the learner reports in heartbeats.
#[derive(Clone, Debug, Default)]
pub struct Report {
    pub stats: ParticipantStats,
    pub gauges: HashMap<String, f64>,
}

/// Heartbeats until the process ends: publishes each run state, re-registers when the coordinator asks
/// (it restarted), keeps trying when it cannot be reached.
pub async fn heartbeats(
    mut client: Client,
    who: Identity,
    mut id: String,
    mut interval: Duration,
    report: Arc<Mutex<Report>>,
    intake: Arc<super::service::Shared>,
    run: watch::Sender<RunState>,
) {
    loop {
        tokio::time::sleep(interval).await;
        let mut stats = report.lock().map(|r| r.stats.clone()).unwrap_or_default();
        stats.gauges = report.lock().map(|r| r.gauges.clone()).unwrap_or_default();
        // The intake's counters are live, not only at the end of an iteration.
        let counters = &intake.counters;
        let load = |counter: &std::sync::atomic::AtomicU64| counter.load(std::sync::atomic::Ordering::Relaxed);
        let stale = load(&counters.stale);
        stats.chunks_dropped = stale;
        for (gauge, count) in [
            ("stale_chunks", stale),
            ("refused_malformed_chunks", load(&counters.malformed)),
            ("refused_wrong_epoch_chunks", load(&counters.wrong_epoch)),
            ("refused_repeated_chunks", load(&counters.duplicate)),
        ] {
            stats.gauges.insert(gauge.into(), count as f64);
        }
        let request = HeartbeatRequest {
            assigned_id: id.clone(),
            stats: Some(stats),
        };
        match client.heartbeat(request).await {
            Ok(reply) => {
                let reply = reply.into_inner();
                if reply.reregister {
                    match register(&mut client, &who).await {
                        Ok((new_id, state, new_interval)) => {
                            tracing::info!(id = %new_id, "registered again");
                            id = new_id;
                            interval = new_interval;
                            run.send_replace(state);
                        }
                        Err(error) => tracing::warn!(%error, "registering again failed"),
                    }
                } else if let Some(state) = reply.run {
                    run.send_if_modified(|current| {
                        let changed = *current != state;
                        *current = state;
                        changed
                    });
                }
            }
            Err(status) => tracing::warn!(error = status.message(), "heartbeat failed"),
        }
    }
}

/// Uploads a checkpoint made of `files`.
pub async fn upload(
    client: &mut Client,
    limits: &MessageLimits,
    meta: CheckpointMeta,
    files: Vec<(String, Vec<u8>)>,
) -> Result<CheckpointMeta, RoleError> {
    let mut meta = meta;
    meta.files = files
        .iter()
        .map(|(name, data)| CheckpointFile {
            name: name.clone(),
            size: data.len() as u64,
            sha256: sha256_hex(data),
        })
        .collect();
    let payload = Bytes::from(files.into_iter().flat_map(|(_, data)| data).collect::<Vec<u8>>());
    let header = CheckpointHeader {
        meta: Some(meta),
        total_size: payload.len() as u64,
    };
    let frames: Vec<CheckpointChunk> = split(header, payload, limits.chunk_payload_bytes()).collect();
    let reply = client
        .upload_checkpoint(tokio_stream::iter(frames))
        .await
        .map_err(rpc("UploadCheckpoint"))?
        .into_inner();
    reply
        .stored
        .ok_or_else(|| RoleError::Protocol("UploadCheckpoint answered without the stored checkpoint".into()))
}

/// The newest checkpoint of `phase`, if any.
pub async fn newest_of_phase(client: &mut Client, phase: &str) -> Result<Option<CheckpointMeta>, RoleError> {
    let listing = client
        .list_checkpoints(ListCheckpointsRequest::default())
        .await
        .map_err(rpc("ListCheckpoints"))?
        .into_inner();
    Ok(listing
        .checkpoints
        .into_iter()
        .filter(|c| c.phase == phase)
        .max_by_key(|c| (c.iteration, c.created_unix_ms)))
}

/// Pulls checkpoint `id` and verifies every file against the manifest.
pub async fn pull(client: &mut Client, id: &str) -> Result<Vec<(String, Bytes)>, RoleError> {
    let stream = client
        .pull_checkpoint(PullCheckpointRequest { id: id.to_string() })
        .await
        .map_err(rpc("PullCheckpoint"))?
        .into_inner();
    let done = reassemble::<CheckpointChunk, _>(stream, MAX_CHECKPOINT_BYTES).await?;
    Ok(unpack_checkpoint_files(&done.header, &done.payload)?)
}
