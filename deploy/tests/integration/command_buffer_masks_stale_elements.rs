//! Per-element freshness of the command: an element a source stops updating is masked out after the
//! timeout and reads as zero, never as its stale value; the active mode's mask and freshness combine.

use crate::common;
use std::convert::Infallible;

use hover_core::command::NamedMode;
use hover_core::robot::RobotModel;
use hover_deploy::command_mode::ModeMasks;
use hover_deploy::command_source::{
    CommandBuffer, CommandElement, CommandError, CommandLayout, CommandSource, ElementSample,
};

/// A test double of a VR headset: it tracks the head and both hands, and can lose a hand.
struct Headset {
    elements: Vec<usize>,
    lost: Vec<usize>,
    last_seen: Vec<f64>,
}

impl CommandSource for Headset {
    type Error = Infallible;

    fn poll(&mut self, now: f64, out: &mut Vec<ElementSample>) -> Result<(), Infallible> {
        for (slot, &element) in self.elements.iter().enumerate() {
            if !self.lost.contains(&element) {
                self.last_seen[slot] = now;
            }
            // A lost hand is still reported, with the time it was last seen.
            out.push(ElementSample {
                element,
                timestamp: self.last_seen[slot],
                values: vec![slot as f64 + 1.0, 0.5, 1.0],
            });
        }
        Ok(())
    }
}

#[test]
fn a_lost_hand_is_masked_after_the_timeout_and_reads_as_zero() {
    let model = RobotModel::h1();
    let layout = common::hover_layout(&model);
    assert_eq!(layout.len(), 49);
    assert_eq!(layout.width(), 23 * 3 + 19 + 7);
    let masks = ModeMasks::for_layout(&common::core_layout(&model)).unwrap();
    let left = layout.index_of("left_hand_keypoint").unwrap();
    let right = layout.index_of("right_hand_keypoint").unwrap();
    let head = layout.index_of("head_keypoint").unwrap();
    let mut headset = Headset {
        elements: vec![head, left, right],
        lost: vec![],
        last_seen: vec![0.0; 3],
    };
    let mut buffer = CommandBuffer::new(layout.clone(), 0.11).unwrap();
    let wanted = masks.mask(NamedMode::OmniH2o);
    let mut samples = Vec::new();
    let mut step = |buffer: &mut CommandBuffer, headset: &mut Headset, now: f64| {
        samples.clear();
        headset.poll(now, &mut samples).unwrap();
        for s in &samples {
            buffer.apply(s).unwrap();
        }
        buffer.masked_command(now, wanted)
    };

    let command = step(&mut buffer, &mut headset, 1.0);
    assert_eq!(command.mask.iter().filter(|&&b| b).count(), 3);
    assert_eq!(&command.values[layout.range(left)], &[2.0, 0.5, 1.0]);
    assert_eq!(command.newest_update, Some(1.0));

    headset.lost.push(left);
    let mut now = 1.0;
    for _ in 0..5 {
        now += 0.02;
        let command = step(&mut buffer, &mut headset, now);
        assert!(command.mask[left], "within the timeout at {now}");
    }
    now += 0.02; // 0.12 s since the hand was last seen
    let command = step(&mut buffer, &mut headset, now);
    assert!(!command.mask[left]);
    assert!(command.mask[right] && command.mask[head]);
    assert_eq!(&command.values[layout.range(left)], &[0.0, 0.0, 0.0]);
    assert_eq!(command.newest_update, Some(now));

    headset.lost.clear();
    now += 0.02;
    assert!(step(&mut buffer, &mut headset, now).mask[left], "the hand is back");
}

#[test]
fn an_element_the_mode_does_not_want_stays_masked_even_when_fresh() {
    let model = RobotModel::h1();
    let layout = common::hover_layout(&model);
    let masks = ModeMasks::for_layout(&common::core_layout(&model)).unwrap();
    let mut buffer = CommandBuffer::new(layout.clone(), 0.1).unwrap();
    for element in 0..layout.len() {
        let width = layout.elements()[element].width;
        buffer
            .apply(&ElementSample {
                element,
                timestamp: 2.0,
                values: vec![1.0; width],
            })
            .unwrap();
    }
    let expected_counts = [
        (NamedMode::Full, 49),
        (NamedMode::HumanPlus, 26),
        (NamedMode::ExBody, 16),
        (NamedMode::H2o, 12),
        (NamedMode::OmniH2o, 3),
        (NamedMode::TwoHands, 2),
        (NamedMode::LeftHand, 1),
        (NamedMode::Head, 1),
    ];
    for (mode, count) in expected_counts {
        let command = buffer.masked_command(2.05, masks.mask(mode));
        assert_eq!(command.mask, masks.mask(mode), "{mode:?}");
        assert_eq!(command.mask.iter().filter(|&&b| b).count(), count, "{mode:?}");
        let nonzero = command.values.iter().filter(|&&v| v != 0.0).count();
        let wanted_width: usize = (0..layout.len())
            .filter(|&i| command.mask[i])
            .map(|i| layout.elements()[i].width)
            .sum();
        assert_eq!(nonzero, wanted_width, "{mode:?}: values outside the mask must be zero");
    }
    let none = buffer.masked_command(9.0, masks.mask(NamedMode::Full));
    assert!(none.mask.iter().all(|&b| !b));
    assert_eq!(none.newest_update, None);
}

#[test]
fn a_late_sample_does_not_overwrite_a_newer_one() {
    let layout = CommandLayout::new(vec![CommandElement {
        name: "root.root_height".into(),
        width: 1,
    }])
    .unwrap();
    let mut buffer = CommandBuffer::new(layout, 0.1).unwrap();
    let sample = |t: f64, v: f64| ElementSample {
        element: 0,
        timestamp: t,
        values: vec![v],
    };
    buffer.apply(&sample(1.0, 0.9)).unwrap();
    buffer.apply(&sample(0.95, 0.5)).unwrap();
    let command = buffer.masked_command(1.0, &[true]);
    assert_eq!(command.values, vec![0.9]);
    assert_eq!(command.newest_update, Some(1.0));
}

#[test]
fn bad_samples_are_rejected_with_the_element_named() {
    let layout = CommandLayout::new(vec![CommandElement {
        name: "keypoint.head".into(),
        width: 3,
    }])
    .unwrap();
    let mut buffer = CommandBuffer::new(layout, 0.1).unwrap();
    let sample = |element, timestamp, values: Vec<f64>| ElementSample {
        element,
        timestamp,
        values,
    };
    let wrong_width = buffer.apply(&sample(0, 1.0, vec![0.0; 2])).unwrap_err();
    assert!(matches!(&wrong_width, CommandError::WrongWidth { name, .. } if name == "keypoint.head"));
    let nan = buffer.apply(&sample(0, 1.0, vec![0.0, f64::NAN, 0.0])).unwrap_err();
    assert!(matches!(nan, CommandError::NonFiniteValue { index: 1, .. }));
    let time = buffer.apply(&sample(0, f64::INFINITY, vec![0.0; 3])).unwrap_err();
    assert!(matches!(time, CommandError::NonFiniteTimestamp { .. }));
    let unknown = buffer.apply(&sample(4, 1.0, vec![0.0; 3])).unwrap_err();
    assert_eq!(unknown, CommandError::UnknownElement { element: 4, len: 1 });
    assert!(
        buffer.fresh_mask(1.0).iter().all(|&b| !b),
        "rejected samples leave nothing behind"
    );
}

#[test]
fn layouts_reject_duplicates_and_empty_elements() {
    let element = |name: &str, width| CommandElement {
        name: name.into(),
        width,
    };
    assert!(CommandLayout::new(vec![]).is_err());
    assert!(CommandLayout::new(vec![element("a", 1), element("a", 3)]).is_err());
    assert!(CommandLayout::new(vec![element("a", 0)]).is_err());
    assert!(CommandLayout::new(vec![element("", 1)]).is_err());
    assert!(CommandBuffer::new(CommandLayout::new(vec![element("a", 1)]).unwrap(), f64::NAN).is_err());
}

#[test]
fn mode_masks_are_cores_mode_masks_over_the_same_elements() {
    let model = RobotModel::h1();
    let core = common::core_layout(&model);
    let runtime = common::hover_layout(&model);
    let names: Vec<&str> = runtime.names().collect();
    let core_names: Vec<&str> = core.elements.iter().map(|e| e.name.as_str()).collect();
    assert_eq!(names, core_names);
    let masks = ModeMasks::for_layout(&core).unwrap();
    for mode in NamedMode::ALL {
        let expected: Vec<bool> = mode.mask(&core).unwrap().bits().collect();
        assert_eq!(masks.mask(mode), expected, "{mode:?}");
    }
}
