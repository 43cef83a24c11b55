//! The teleoperation stream over loopback gRPC: elements a client streams reach the command buffer, and
//! one whose updates stop is masked out after the timeout while the others stay. The server's clock is a
//! manual one, so the test does not depend on scheduling.

use crate::common;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use hover_core::command::NamedMode;
use hover_core::robot::RobotModel;
use hover_deploy::command_mode::ModeMasks;
use hover_deploy::command_source::{CommandBuffer, CommandSource, ElementSample};
use hover_deploy::teleop::{CommandFrame, ElementUpdate, TeleopService, TeleopSource};

fn update(name: &str, values: &[f64]) -> ElementUpdate {
    ElementUpdate {
        name: name.into(),
        values: values.to_vec(),
    }
}

/// Waits (up to 10 s of wall time) until the source has received `count` samples.
fn receive(source: &mut TeleopSource, count: usize) -> Vec<ElementSample> {
    let deadline = Instant::now() + Duration::from_secs(10);
    let mut got = Vec::new();
    while got.len() < count {
        source.poll(0.0, &mut got).unwrap();
        assert!(
            Instant::now() < deadline,
            "only {} of {count} samples arrived",
            got.len()
        );
        std::thread::sleep(Duration::from_millis(2));
    }
    got
}

#[test]
fn an_element_whose_updates_stop_is_masked_after_the_timeout() {
    let model = RobotModel::h1();
    let layout = common::hover_layout(&model);
    let masks = ModeMasks::for_layout(&common::core_layout(&model)).unwrap();
    let wanted = masks.mask(NamedMode::TwoHands).to_vec();
    let left = layout.index_of("left_hand_keypoint").unwrap();
    let right = layout.index_of("right_hand_keypoint").unwrap();

    // The loop's clock, in microseconds, set by the test.
    let clock_us = Arc::new(AtomicU64::new(0));
    let read = clock_us.clone();
    let clock = Arc::new(move || read.load(Ordering::SeqCst) as f64 * 1e-6);
    let (service, mut source) = TeleopService::new(layout.clone(), clock);
    let mut buffer = CommandBuffer::new(layout, 0.1).unwrap();

    let stream = common::teleop::serve_on_loopback(service);
    let send = |elements: Vec<ElementUpdate>| stream.send(CommandFrame { elements });

    // t = 0: both hands.
    send(vec![
        update("left_hand_keypoint", &[0.3, 0.2, 1.0]),
        update("right_hand_keypoint", &[0.3, -0.2, 1.0]),
    ]);
    for s in receive(&mut source, 2) {
        buffer.apply(&s).unwrap();
    }
    let command = buffer.masked_command(0.0, &wanted);
    assert!(command.mask[left] && command.mask[right]);

    // t = 0.05 and 0.15: the right hand stops; a malformed update is dropped, not applied.
    for t_us in [50_000, 150_000] {
        clock_us.store(t_us, Ordering::SeqCst);
        send(vec![
            update("left_hand_keypoint", &[0.35, 0.2, 1.0]),
            update("no_such_element", &[1.0]),
            update("right_hand_keypoint", &[f64::NAN, 0.0, 0.0]),
        ]);
        for s in receive(&mut source, 1) {
            assert_eq!(s.element, left);
            assert_eq!(
                s.timestamp,
                t_us as f64 * 1e-6,
                "stamped with the loop's clock on arrival"
            );
            buffer.apply(&s).unwrap();
        }
    }
    let at_005 = buffer.masked_command(0.05, &wanted);
    assert!(
        at_005.mask[left] && at_005.mask[right],
        "within the timeout both hands hold"
    );
    let at_015 = buffer.masked_command(0.15, &wanted);
    assert!(at_015.mask[left], "the left hand keeps updating");
    assert!(!at_015.mask[right], "the right hand stopped 0.15 s ago: masked");
    let range = buffer.layout().range(right);
    assert!(
        at_015.values[range].iter().all(|&v| v == 0.0),
        "a masked hand reads as zero"
    );
    let left_range = buffer.layout().range(left);
    assert_eq!(&at_015.values[left_range], &[0.35, 0.2, 1.0]);

    let common::teleop::TeleopStream { runtime, frames, call } = stream;
    drop(frames);
    let summary = runtime.block_on(call).unwrap();
    assert_eq!(summary.frames_received, 3);
    assert_eq!(summary.elements_applied, 4);
    assert_eq!(summary.elements_rejected, 4);
}
