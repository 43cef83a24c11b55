use bytes::Bytes;
use hover_proto::limits::MessageLimits;
use hover_proto::transfer::{reassemble, sha256_hex, split};
use hover_proto::{CheckpointChunk, CheckpointFile, CheckpointHeader, CheckpointMeta, PullCheckpointRequest};

use crate::common::{coordinator, serve, TestCoordinator};

const LIMIT: usize = 64 * 1024;

fn payload(len: usize) -> Vec<u8> {
    // A pattern that differs from chunk to chunk, so reordering could not go unnoticed.
    (0..len).map(|i| (i.wrapping_mul(2_654_435_761) >> 13) as u8).collect()
}

#[tokio::test]
async fn multi_megabyte_checkpoint_round_trips_under_a_small_limit() {
    let limits = MessageLimits::symmetric(LIMIT).unwrap();
    let address = serve(TestCoordinator::new(limits), limits, None).await;
    let mut client = coordinator(address, limits).await;

    let (policy, optimizer) = (payload(3 << 20), payload((1 << 20) + 17));
    let files = [("policy.safetensors", &policy), ("optimizer.safetensors", &optimizer)];
    let meta = CheckpointMeta {
        run: "run-1".to_string(),
        phase: "oracle".to_string(),
        iteration: 42,
        files: files
            .iter()
            .map(|(name, data)| CheckpointFile {
                name: name.to_string(),
                size: data.len() as u64,
                sha256: sha256_hex(data),
            })
            .collect(),
        ..Default::default()
    };
    let whole: Bytes = [policy.as_slice(), optimizer.as_slice()].concat().into();
    let header = CheckpointHeader {
        meta: Some(meta.clone()),
        total_size: whole.len() as u64,
    };
    let frames: Vec<CheckpointChunk> = split(header, whole.clone(), limits.chunk_payload_bytes()).collect();
    assert!(
        frames.len() > 80,
        "{} frames: the payload must need many chunks",
        frames.len()
    );

    let stored = client
        .upload_checkpoint(tokio_stream::iter(frames))
        .await
        .unwrap()
        .into_inner()
        .stored;
    assert_eq!(stored, Some(meta));

    let pulled = client
        .pull_checkpoint(PullCheckpointRequest::default())
        .await
        .unwrap()
        .into_inner();
    let done = reassemble(pulled, 16 << 20).await.unwrap();
    assert_eq!(done.payload, whole);
    assert_eq!(done.sha256, sha256_hex(&whole));
}
