use bytes::Bytes;
use hover_proto::limits::MessageLimits;
use hover_proto::transfer::ChunkMessage;
use hover_proto::transfer::{sha256_hex, Frame};
use hover_proto::{
    CheckpointChunk, CheckpointFile, CheckpointHeader, CheckpointMeta, DataChunk, Tensor, TrajectoryChunk,
    TransferTrailer,
};
use tokio_stream::StreamExt;
use tonic::Code;

use crate::common::{coordinator, learner, serve, serve_default, valid_chunk, TestCoordinator};

/// Pushes `chunks` and returns each ack's reason (empty when accepted).
async fn push(chunks: Vec<TrajectoryChunk>) -> Vec<String> {
    let mut client = learner(serve_default().await).await;
    let acks = client
        .push_trajectories(tokio_stream::iter(chunks))
        .await
        .unwrap()
        .into_inner();
    let acks: Vec<_> = acks.collect::<Result<Vec<_>, _>>().await.unwrap();
    acks.into_iter()
        .map(|ack| {
            assert_eq!(ack.accepted, ack.reason.is_empty());
            ack.reason
        })
        .collect()
}

#[tokio::test]
async fn well_formed_chunk_is_accepted() {
    assert_eq!(push(vec![valid_chunk(4, 3)]).await, vec![String::new()]);
}

#[tokio::test]
async fn malformed_trajectory_chunks_are_refused_naming_the_field() {
    let mut bad_shape = valid_chunk(4, 3);
    bad_shape.observations[0] = Tensor::from_f32("student", &[4, 3, 7], &[0.0; 84]).unwrap();
    let mut nan = valid_chunk(4, 3);
    let mut values = nan.rewards.as_ref().unwrap().to_f32_vec();
    values[7] = f32::NAN;
    nan.rewards = Some(Tensor::from_f32("rewards", &[4, 3], &values).unwrap());
    let mut short_bytes = valid_chunk(4, 3);
    short_bytes.actions.as_mut().unwrap().data = Bytes::from(vec![0u8; 4 * 3 * 3 * 4 - 2]);
    let mut missing_observation = valid_chunk(4, 3);
    missing_observation.observations.clear();
    let mut bad_flag = valid_chunk(4, 3);
    bad_flag.terminated = Bytes::from({
        let mut flags = vec![0u8; 12];
        flags[5] = 2;
        flags
    });
    let mut zero_std = valid_chunk(4, 3);
    zero_std.action_stds = Some(Tensor::from_f32("action_stds", &[4, 3, 3], &[0.0; 36]).unwrap());
    let mut bad_episode = valid_chunk(4, 3);
    bad_episode.episodes[0].env_index = 3;

    let reasons = push(vec![
        bad_shape,
        nan,
        short_bytes,
        missing_observation,
        bad_flag,
        zero_std,
        bad_episode,
    ])
    .await;
    let expected = [
        "observations[\"student\"].shape: expected [4, 3, 8], got [4, 3, 7]",
        "rewards[2, 1]: non-finite value NaN",
        "actions: expected 144 bytes, got 142",
        "observations: observation \"student\" is required in this phase but missing",
        "terminated[5]: flag must be 0 or 1, is 2",
        "action_stds[0, 0, 0]: standard deviation must be positive",
        "episodes[0].env_index: 3 is outside the chunk's 3 environments",
    ];
    for (reason, expected) in reasons.iter().zip(expected) {
        assert!(reason.contains(expected), "{expected:?} not in {reason:?}");
    }
    assert_eq!(reasons.len(), expected.len());
}

fn checkpoint_frames(payload: &[u8]) -> Vec<Frame<CheckpointHeader>> {
    let meta = CheckpointMeta {
        run: "run-1".to_string(),
        phase: "oracle".to_string(),
        files: vec![CheckpointFile {
            name: "policy.safetensors".to_string(),
            size: payload.len() as u64,
            sha256: sha256_hex(payload),
        }],
        ..Default::default()
    };
    let header = CheckpointHeader {
        meta: Some(meta),
        total_size: payload.len() as u64,
    };
    let data = payload.chunks(1000).enumerate().map(|(index, data)| {
        Frame::Data(DataChunk {
            sequence: index as u64,
            data: Bytes::copy_from_slice(data),
        })
    });
    std::iter::once(Frame::Header(header))
        .chain(data)
        .chain(std::iter::once(Frame::Trailer(TransferTrailer {
            sha256: sha256_hex(payload),
        })))
        .collect()
}

async fn upload(frames: Vec<Frame<CheckpointHeader>>, max_checkpoint_bytes: u64) -> tonic::Status {
    let limits = MessageLimits::default();
    let address = serve(
        TestCoordinator {
            max_checkpoint_bytes,
            ..TestCoordinator::new(limits)
        },
        limits,
        None,
    )
    .await;
    let mut client = coordinator(address, limits).await;
    let messages: Vec<CheckpointChunk> = frames.into_iter().map(CheckpointChunk::from_frame).collect();
    client
        .upload_checkpoint(tokio_stream::iter(messages))
        .await
        .unwrap_err()
}

#[tokio::test]
async fn out_of_order_data_chunk_is_refused() {
    let mut frames = checkpoint_frames(&[7u8; 5000]);
    frames.swap(2, 3);
    let status = upload(frames, 1 << 20).await;
    assert_eq!(status.code(), Code::InvalidArgument);
    assert!(
        status.message().contains("data.sequence: expected 1, got 2"),
        "{}",
        status.message()
    );
}

#[tokio::test]
async fn wrong_sha256_is_refused() {
    let mut frames = checkpoint_frames(&[7u8; 5000]);
    let last = frames.len() - 1;
    frames[last] = Frame::Trailer(TransferTrailer {
        sha256: sha256_hex(b"something else"),
    });
    let status = upload(frames, 1 << 20).await;
    assert_eq!(status.code(), Code::DataLoss);
    assert!(status.message().contains("trailer.sha256"), "{}", status.message());
}

#[tokio::test]
async fn data_beyond_the_declared_size_is_refused() {
    let mut frames = checkpoint_frames(&[7u8; 5000]);
    if let Frame::Header(header) = &mut frames[0] {
        header.total_size = 4500;
    }
    let status = upload(frames, 1 << 20).await;
    assert_eq!(status.code(), Code::InvalidArgument);
    assert!(
        status.message().contains("more than the declared 4500"),
        "{}",
        status.message()
    );
}

#[tokio::test]
async fn declared_size_over_the_bound_is_refused() {
    let status = upload(checkpoint_frames(&[7u8; 5000]), 4096).await;
    assert_eq!(status.code(), Code::ResourceExhausted);
    assert!(
        status
            .message()
            .contains("header.total_size: declared 5000 bytes exceeds the bound of 4096"),
        "{}",
        status.message()
    );
}

#[tokio::test]
async fn transfer_without_trailer_is_refused() {
    let mut frames = checkpoint_frames(&[7u8; 5000]);
    frames.pop();
    let status = upload(frames, 1 << 20).await;
    assert_eq!(status.code(), Code::InvalidArgument);
    assert!(
        status
            .message()
            .contains("ended before its trailer (5000 of 5000 bytes"),
        "{}",
        status.message()
    );
}
