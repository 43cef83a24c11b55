use bytes::Bytes;
use hover_proto::limits::MessageLimits;
use hover_proto::transfer::{describe_files, reassemble, sha256_hex, split};
use hover_proto::{
    CheckpointChunk, CheckpointHeader, CheckpointMeta, GetPolicyRequest, PolicyChunk, PullCheckpointRequest,
};
use tonic::Code;

use crate::common::{coordinator, learner_with, policy, serve, TestCoordinator};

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
        files: describe_files(files.iter().map(|(name, data)| (*name, data.as_slice()))),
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

#[tokio::test]
async fn policy_streams_in_chunks_under_a_small_limit() {
    let limits = MessageLimits::symmetric(LIMIT).unwrap();
    let address = serve(TestCoordinator::new(limits), limits, None).await;
    let mut client = learner_with(address, limits).await;
    let stream = client
        .get_policy(GetPolicyRequest { min_version: 5 })
        .await
        .unwrap()
        .into_inner();
    let done = reassemble::<PolicyChunk, _>(stream, 8 << 20).await.unwrap();
    let (header, bytes) = policy();
    assert_eq!(done.header, header);
    assert_eq!(done.payload, bytes);

    let too_new = client
        .get_policy(GetPolicyRequest { min_version: 6 })
        .await
        .unwrap_err();
    assert_eq!(too_new.code(), Code::NotFound);
}

#[tokio::test]
async fn pulled_policy_over_the_clients_bound_is_refused() {
    let limits = MessageLimits::symmetric(LIMIT).unwrap();
    let address = serve(TestCoordinator::new(limits), limits, None).await;
    let mut client = learner_with(address, limits).await;
    let stream = client
        .get_policy(GetPolicyRequest::default())
        .await
        .unwrap()
        .into_inner();
    let error = reassemble::<PolicyChunk, _>(stream, 1 << 20).await.unwrap_err();
    assert!(
        error.to_string().contains("exceeds the bound of 1048576 bytes"),
        "{error}"
    );
}
