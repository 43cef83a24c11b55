//! A client that streams faster than the loop takes its commands cannot grow the runtime's memory: the
//! inbox keeps the newest `INBOX_CAPACITY` samples, and the drops are counted on both sides.

use crate::common;
use std::sync::Arc;
use std::time::{Duration, Instant};

use hover_core::robot::RobotModel;
use hover_deploy::command_source::CommandSource;
use hover_deploy::teleop::{CommandFrame, ElementUpdate, TeleopService, INBOX_CAPACITY};

#[test]
fn regression_teleop_inbox_keeps_the_newest_samples_and_counts_the_dropped() {
    let model = RobotModel::h1();
    let layout = common::hover_layout(&model);
    let left = layout.index_of("left_hand_keypoint").unwrap();
    let (service, mut source) = TeleopService::new(layout, Arc::new(|| 0.0));
    let counters = service.clone();
    let stream = common::teleop::serve_on_loopback(service);
    let extra = 100;
    let sent = INBOX_CAPACITY + extra;
    // One frame per sample, the sample's x its index: the loop takes nothing until all have arrived.
    for i in 0..sent {
        stream.send(CommandFrame {
            elements: vec![ElementUpdate {
                name: "left_hand_keypoint".into(),
                values: vec![i as f64, 0.2, 1.0],
            }],
        });
    }
    let common::teleop::TeleopStream { runtime, frames, call } = stream;
    drop(frames);
    let summary = runtime.block_on(call).unwrap();
    assert_eq!(summary.frames_received, sent as u64);
    assert_eq!(summary.elements_applied, sent as u64);
    assert_eq!(summary.elements_dropped, extra as u64);
    assert_eq!(counters.dropped(), extra as u64);

    let deadline = Instant::now() + Duration::from_secs(10);
    let mut received = Vec::new();
    while received.is_empty() && Instant::now() < deadline {
        source.poll(0.0, &mut received).unwrap();
        std::thread::sleep(Duration::from_millis(2));
    }
    assert_eq!(received.len(), INBOX_CAPACITY, "the inbox holds its capacity, no more");
    assert!(received.iter().all(|s| s.element == left));
    let first_kept = received[0].values[0] as usize;
    assert_eq!(first_kept, extra, "the oldest were dropped, the newest kept");
    assert_eq!(received.last().unwrap().values[0] as usize, sent - 1);
}
