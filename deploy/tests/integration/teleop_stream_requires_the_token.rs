//! The teleoperation stream moves the robot's hands: like every other server of the project it refuses a
//! client without the bearer token, or with another one, before any command reaches the loop.

use crate::common;
use std::sync::Arc;

use hover_core::robot::RobotModel;
use hover_deploy::command_source::CommandSource;
use hover_deploy::teleop::{CommandFrame, ElementUpdate, TeleopService};

fn refused_with(token: Option<&str>) -> tonic::Status {
    let model = RobotModel::h1();
    let (service, mut source) = TeleopService::new(common::hover_layout(&model), Arc::new(|| 0.0));
    let (stream, result) = common::teleop::serve_on_loopback_with(service, token);
    // The frame may or may not be sent before the refusal arrives; either way it must not be applied.
    let _ = stream.runtime.block_on(stream.frames.send(CommandFrame {
        elements: vec![ElementUpdate {
            name: "left_hand_keypoint".into(),
            values: vec![0.3, 0.2, 1.0],
        }],
    }));
    drop(stream.frames);
    let outcome = stream.runtime.block_on(result).unwrap();
    let mut received = Vec::new();
    source.poll(0.0, &mut received).unwrap();
    assert!(received.is_empty(), "a refused client's command reached the loop");
    outcome.expect_err("the stream accepted a client without the right token")
}

#[test]
fn regression_teleop_stream_without_a_token_is_refused() {
    let status = refused_with(None);
    assert_eq!(status.code(), tonic::Code::Unauthenticated, "{status}");
}

#[test]
fn teleop_stream_with_another_token_is_refused() {
    let status = refused_with(Some("not-the-token"));
    assert_eq!(status.code(), tonic::Code::Unauthenticated, "{status}");
}
