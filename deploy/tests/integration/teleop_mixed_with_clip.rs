//! A teleoperation stream mixed with a clip: the stream owns the hands (over loopback gRPC), the clip
//! provides every other element. An owned hand is masked until the stream sends it and again once the
//! stream stops, never filled in from the clip; the clip's elements stay fresh throughout.

use crate::common;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use hover_core::command::NamedMode;
use hover_core::motion::builtin;
use hover_core::robot::RobotModel;
use hover_deploy::clip_player::ClipPlayer;
use hover_deploy::command_mode::ModeMasks;
use hover_deploy::command_source::{CommandBuffer, CommandSource};
use hover_deploy::mixed_source::{owned_elements, MixedSource};
use hover_deploy::teleop::{CommandFrame, ElementUpdate, TeleopService};

fn names(list: &[&str]) -> Vec<String> {
    list.iter().map(|s| s.to_string()).collect()
}

#[test]
fn owned_elements_take_element_and_mode_names_and_refuse_unknown_ones() {
    let model = RobotModel::h1();
    let layout = common::hover_layout(&model);
    let masks = ModeMasks::for_layout(&common::core_layout(&model)).unwrap();
    let left = layout.index_of("left_hand_keypoint").unwrap();
    let right = layout.index_of("right_hand_keypoint").unwrap();

    let one = owned_elements(&names(&["left_hand_keypoint"]), &layout, &masks).unwrap();
    assert_eq!(one.iter().filter(|&&o| o).count(), 1);
    assert!(one[left]);

    let two_hands = owned_elements(&names(&["two_hands"]), &layout, &masks).unwrap();
    assert_eq!(two_hands, masks.mask(NamedMode::TwoHands));
    assert!(two_hands[left] && two_hands[right]);

    let error = owned_elements(&names(&["left_hand_keypoint", "left_foot"]), &layout, &masks)
        .unwrap_err()
        .to_string();
    assert!(
        error.contains("'left_foot' is neither a command element") && error.contains("omnih2o"),
        "{error}"
    );
    assert!(owned_elements(&names(&[" "]), &layout, &masks).is_err());
}

#[test]
fn a_stream_owning_the_hands_is_masked_when_it_stops_while_the_clip_goes_on() {
    let model = RobotModel::h1();
    let layout = common::hover_layout(&model);
    let masks = ModeMasks::for_layout(&common::core_layout(&model)).unwrap();
    let owned = owned_elements(&names(&["two_hands"]), &layout, &masks).unwrap();
    let left = layout.index_of("left_hand_keypoint").unwrap();
    let right = layout.index_of("right_hand_keypoint").unwrap();
    let wanted = vec![true; layout.len()];
    let clip_elements: Vec<usize> = (0..layout.len()).filter(|&i| !owned[i]).collect();

    let clock_us = Arc::new(AtomicU64::new(0));
    let read = clock_us.clone();
    let clock = Arc::new(move || read.load(Ordering::SeqCst) as f64 * 1e-6);
    let (service, teleop) = TeleopService::new(layout.clone(), clock);
    let clip = builtin::library().get(0).cloned().unwrap();
    let player = ClipPlayer::new(clip, common::core_layout(&model));
    let mut mixed = MixedSource::new(teleop, player, owned.clone());
    let mut buffer = CommandBuffer::new(layout, 0.1).unwrap();
    let mut tick = |now: f64, buffer: &mut CommandBuffer| {
        let mut samples = Vec::new();
        mixed.poll(now, &mut samples).unwrap();
        for s in &samples {
            buffer.apply(s).unwrap();
        }
        samples.iter().filter(|s| owned[s.element]).count()
    };

    // Before the stream sends anything, the clip provides everything but the hands.
    assert_eq!(tick(0.0, &mut buffer), 0, "the clip's hand values are never taken");
    let command = buffer.masked_command(0.0, &wanted);
    assert!(!command.mask[left] && !command.mask[right]);
    assert!(clip_elements.iter().all(|&i| command.mask[i]));

    let stream = common::teleop::serve_on_loopback(service);

    // t = 0.02: the stream sends both hands; the loop takes them on its next ticks.
    clock_us.store(20_000, Ordering::SeqCst);
    let hands = vec![
        ElementUpdate {
            name: "left_hand_keypoint".into(),
            values: vec![0.3, 0.2, 1.0],
        },
        ElementUpdate {
            name: "right_hand_keypoint".into(),
            values: vec![0.3, -0.2, 1.0],
        },
    ];
    stream.send(CommandFrame { elements: hands });
    let deadline = Instant::now() + Duration::from_secs(10);
    let mut received = 0;
    while received < 2 {
        assert!(Instant::now() < deadline, "the hands did not arrive");
        received += tick(0.02, &mut buffer);
        std::thread::sleep(Duration::from_millis(2));
    }
    let command = buffer.masked_command(0.02, &wanted);
    assert!(command.mask[left] && command.mask[right]);
    let range = buffer.layout().range(left);
    assert_eq!(
        &command.values[range],
        &[0.3, 0.2, 1.0],
        "the stream's value, not the clip's"
    );
    assert!(clip_elements.iter().all(|&i| command.mask[i]));

    // The stream stops; the clip keeps updating its elements; at t = 0.2 the hands are stale.
    clock_us.store(200_000, Ordering::SeqCst);
    assert_eq!(tick(0.2, &mut buffer), 0);
    let command = buffer.masked_command(0.2, &wanted);
    assert!(
        !command.mask[left] && !command.mask[right],
        "stopped hands are masked out"
    );
    assert!(
        clip_elements.iter().all(|&i| command.mask[i]),
        "the clip's elements stay fresh"
    );
}
