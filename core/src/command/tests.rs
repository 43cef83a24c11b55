use std::f64::consts::{FRAC_PI_2, PI};

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::*;
use crate::kinematics::Twist;
use crate::math::{quat_from_rpy, DQuat, DVec3, Pose};
use crate::robot::RobotModel;
use crate::state::{MotionFrame, RobotState};

fn h1_layout() -> CommandLayout {
    CommandLayout::new(&RobotModel::h1())
}

fn reference_standing(model: &RobotModel) -> MotionFrame {
    MotionFrame::from_state(model, &RobotState::default_standing(model))
}

#[test]
fn h1_command_has_49_elements_and_95_values() {
    let layout = h1_layout();
    assert_eq!(layout.num_elements(), 49);
    assert_eq!(layout.value_len(), 95);
    assert_eq!(layout.keypoint_values(), 0..69);
    assert_eq!(layout.joint_values(), 69..88);
    assert_eq!(layout.root_values(), 88..95);
    assert_eq!(layout.group(Half::Upper, ElementKind::Kinematic).len(), 12);
    assert_eq!(layout.group(Half::Lower, ElementKind::Kinematic).len(), 11);
    assert_eq!(layout.group(Half::Upper, ElementKind::Joint).len(), 9);
    assert_eq!(layout.group(Half::Lower, ElementKind::Joint).len(), 10);
    assert_eq!(layout.group(Half::Lower, ElementKind::Root).len(), 7);
    assert!(layout.group(Half::Upper, ElementKind::Root).is_empty());
    let values = layout.value_layout();
    assert_eq!(values.slices.len(), 49);
    assert_eq!(values.len(), 95);
    assert_eq!(values.slice("head_keypoint").unwrap().start, 66);
    assert_eq!(values.slice("root_height").unwrap().start, 94);
    assert_eq!(
        layout.elements[layout.element_index("torso").unwrap()].half,
        Half::Upper
    );
}

#[test]
fn keypoint_command_is_in_the_robot_heading_frame() {
    let model = RobotModel::h1();
    let layout = CommandLayout::new(&model);
    // The robot faces +y (yaw 90°); the reference keypoints sit 1 m further along world +x than the root.
    let root = Pose::new(DVec3::new(1.0, 2.0, 0.9), DQuat::from_rotation_z(FRAC_PI_2));
    let mut reference = reference_standing(&model);
    for p in &mut reference.keypoint_positions {
        *p = root.translation + DVec3::X;
    }
    let q = model.default_q();
    let mut out = vec![0.0f32; 95];
    let input = CommandInput {
        robot_root: &root,
        robot_q: &q,
        reference: &reference,
    };
    write_command(&layout, &input, &mut out).unwrap();
    // World +x seen from a robot facing +y is to its right: (0, −1, 0).
    for k in 0..23 {
        let v = &out[3 * k..3 * k + 3];
        assert!(
            v[0].abs() < 1e-6 && (v[1] + 1.0).abs() < 1e-6 && v[2].abs() < 1e-6,
            "{k}: {v:?}"
        );
    }
}

#[test]
fn joint_and_root_commands_match_hand_computed_values() {
    let model = RobotModel::h1();
    let layout = CommandLayout::new(&model);
    let mut reference = reference_standing(&model);
    // Reference root turned to yaw 90° and moving along world +y at 0.5 m/s: forward in its own frame.
    reference.root = Pose::new(DVec3::new(0.0, 0.0, 0.93), DQuat::from_rotation_z(FRAC_PI_2));
    reference.root_twist = Twist {
        linear: DVec3::new(0.0, 0.5, 0.0),
        angular: DVec3::ZERO,
    };
    reference.q[3] += 0.2;
    let root = Pose::new(DVec3::ZERO, DQuat::from_rotation_z(PI));
    let q = model.default_q();
    let mut out = vec![0.0f32; 95];
    let input = CommandInput {
        robot_root: &root,
        robot_q: &q,
        reference: &reference,
    };
    write_command(&layout, &input, &mut out).unwrap();
    assert!((out[69 + 3] - 0.2).abs() < 1e-6, "knee delta");
    assert!(out[69..88].iter().enumerate().all(|(i, v)| i == 3 || v.abs() < 1e-6));
    let root_terms = &out[88..95];
    let expected = [0.5, 0.0, 0.0, 0.0, 0.0, -FRAC_PI_2, 0.93];
    for (i, (a, e)) in root_terms.iter().zip(expected).enumerate() {
        assert!((*a as f64 - e).abs() < 1e-6, "root term {i}: {a} vs {e}");
    }

    // Roll and pitch of the reference; the yaw delta wraps: reference −170°, robot +170° → +20°.
    reference.root.rotation = quat_from_rpy(0.2, 0.1, (-170.0f64).to_radians());
    let root = Pose::new(DVec3::ZERO, DQuat::from_rotation_z(170.0f64.to_radians()));
    let input = CommandInput {
        robot_root: &root,
        robot_q: &q,
        reference: &reference,
    };
    write_command(&layout, &input, &mut out).unwrap();
    assert!((out[91] - 0.2).abs() < 1e-6 && (out[92] - 0.1).abs() < 1e-6);
    assert!((out[93] as f64 - 20.0f64.to_radians()).abs() < 1e-6, "{}", out[93]);
}

#[test]
fn masking_zeroes_exactly_the_masked_elements_values() {
    let model = RobotModel::h1();
    let layout = CommandLayout::new(&model);
    let reference = reference_standing(&model);
    let state = RobotState::default_standing(&model);
    let input = CommandInput {
        robot_root: &state.root,
        robot_q: &state.q,
        reference: &reference,
    };
    let mut full = vec![0.0f32; 95];
    write_command(&layout, &input, &mut full).unwrap();
    let mask = NamedMode::OmniH2o.mask(&layout).unwrap();
    let mut masked = vec![0.0f32; 95];
    write_masked_command(&layout, &input, &mask, &mut masked).unwrap();
    for e in &layout.elements {
        let on = mask.get(layout.element_index(&e.name).unwrap());
        for v in e.value_start..e.value_start + e.value_len {
            assert_eq!(masked[v], if on { full[v] } else { 0.0 }, "{}", e.name);
        }
    }
    // The head keypoint is 0.75 m above the pelvis: a non-zero entry that survives.
    assert!((masked[66 + 2] - 0.75).abs() < 1e-6);
}

#[test]
fn masking_keeps_the_on_elements_values_and_zeroes_the_rest_in_every_mode() {
    let layout = CommandLayout::new(&RobotModel::h1());
    let values: Vec<f32> = (1..=layout.value_len()).map(|v| v as f32).collect();
    for mode in NamedMode::ALL {
        let mask = mode.mask(&layout).unwrap();
        let mut masked = values.clone();
        apply_mask(&layout, &mask, &mut masked).unwrap();
        for (i, e) in layout.elements.iter().enumerate() {
            let range = e.value_start..e.value_start + e.value_len;
            let expected = if mask.get(i) {
                &values[range.clone()]
            } else {
                &[0.0; 3][..e.value_len]
            };
            assert_eq!(&masked[range], expected, "{mode:?}: {}", e.name);
        }
    }
}

#[test]
fn wrong_lengths_are_errors_naming_the_input() {
    let model = RobotModel::h1();
    let layout = CommandLayout::new(&model);
    let reference = reference_standing(&model);
    let root = Pose::IDENTITY;
    let q = vec![0.0; 18];
    let input = CommandInput {
        robot_root: &root,
        robot_q: &q,
        reference: &reference,
    };
    let err = write_command(&layout, &input, &mut [0.0; 95]).unwrap_err();
    assert!(err.to_string().contains("robot_q"), "{err}");
    assert!(write_command(&layout, &input, &mut [0.0; 94]).is_err());
}

fn names_on(layout: &CommandLayout, mask: &CommandMask) -> Vec<String> {
    layout
        .elements
        .iter()
        .zip(mask.bits())
        .filter(|(_, on)| *on)
        .map(|(e, _)| e.name.clone())
        .collect()
}

#[test]
fn named_modes_match_the_command_space_table() {
    let layout = h1_layout();
    let upper_joints = [
        "torso",
        "left_shoulder_pitch",
        "left_shoulder_roll",
        "left_shoulder_yaw",
        "left_elbow",
        "right_shoulder_pitch",
        "right_shoulder_roll",
        "right_shoulder_yaw",
        "right_elbow",
    ];
    let root: Vec<&str> = RootTerm::ALL.iter().map(|t| t.name()).collect();
    let exbody: Vec<&str> = upper_joints.iter().copied().chain(root.iter().copied()).collect();
    assert_eq!(names_on(&layout, &NamedMode::ExBody.mask(&layout).unwrap()), exbody);

    let humanplus = names_on(&layout, &NamedMode::HumanPlus.mask(&layout).unwrap());
    assert_eq!(humanplus.len(), 26);
    assert_eq!(humanplus[0], "left_hip_yaw");
    assert!(humanplus
        .iter()
        .all(|n| layout.elements[layout.element_index(n).unwrap()].kind != ElementKind::Kinematic));

    let h2o = [
        "left_ankle_link",
        "right_ankle_link",
        "left_shoulder_pitch_link",
        "left_shoulder_roll_link",
        "left_shoulder_yaw_link",
        "left_elbow_link",
        "right_shoulder_pitch_link",
        "right_shoulder_roll_link",
        "right_shoulder_yaw_link",
        "right_elbow_link",
        "left_hand_keypoint",
        "right_hand_keypoint",
    ];
    assert_eq!(names_on(&layout, &NamedMode::H2o.mask(&layout).unwrap()), h2o);
    let vr = ["left_hand_keypoint", "right_hand_keypoint", "head_keypoint"];
    assert_eq!(names_on(&layout, &NamedMode::OmniH2o.mask(&layout).unwrap()), vr);
    assert_eq!(names_on(&layout, &NamedMode::TwoHands.mask(&layout).unwrap()), vr[..2]);
    assert_eq!(names_on(&layout, &NamedMode::LeftHand.mask(&layout).unwrap()), vr[..1]);
    assert_eq!(
        names_on(&layout, &NamedMode::RightHand.mask(&layout).unwrap()),
        vr[1..2]
    );
    assert_eq!(names_on(&layout, &NamedMode::Head.mask(&layout).unwrap()), vr[2..]);
    assert_eq!(NamedMode::Full.mask(&layout).unwrap(), CommandMask::all(49));
}

#[test]
fn a_mode_without_matching_keypoints_is_an_error() {
    let mut layout = h1_layout();
    let head = layout.element_index("head_keypoint").unwrap();
    layout.elements[head].name = "crown".into();
    let err = NamedMode::Head.mask(&layout).unwrap_err();
    assert!(err.to_string().contains("mode head"), "{err}");
}

const EPISODES: usize = 10_000;

/// |observed − expected| within 5 binomial standard deviations.
fn assert_frequency(what: &str, count: usize, n: usize, p: f64) {
    let sigma = (p * (1.0 - p) / n as f64).sqrt();
    let f = count as f64 / n as f64;
    assert!(
        (f - p).abs() <= 5.0 * sigma + 1e-12,
        "{what}: frequency {f}, expected {p} ± 5·{sigma}"
    );
}

fn sampler(config: MaskSamplerConfig, switch: ModeSwitch) -> MaskSampler {
    MaskSampler::new(
        &MaskConfig {
            sampler: config,
            switch,
        },
        &h1_layout(),
    )
    .unwrap()
}

/// The paper sampler's groups over the H1's layout.
fn paper_groups(layout: &CommandLayout) -> Vec<Vec<usize>> {
    [
        (Half::Upper, ElementKind::Kinematic),
        (Half::Upper, ElementKind::Joint),
        (Half::Lower, ElementKind::Kinematic),
        (Half::Lower, ElementKind::Joint),
        (Half::Lower, ElementKind::Root),
    ]
    .iter()
    .map(|&(h, k)| layout.group(h, k))
    .collect()
}

/// The probability that the paper's sampler (both probabilities 0.5) draws an empty mask: a group is
/// empty when its mode bit is off or every element is dropped. Empty masks are redrawn, so frequencies
/// are conditional on a non-empty mask.
fn paper_empty_probability(groups: &[Vec<usize>]) -> f64 {
    groups.iter().map(|g| paper_group_empty(g.len())).product()
}

/// The probability that a group of `n` elements comes out empty.
fn paper_group_empty(n: usize) -> f64 {
    0.5 + 0.5 * 0.5f64.powi(n as i32)
}

#[test]
fn paper_sampler_bit_frequencies_match_their_distribution() {
    let layout = h1_layout();
    let s = sampler(
        MaskSamplerConfig::Paper {
            mode_probability: 0.5,
            keep_probability: 0.5,
        },
        ModeSwitch::Never,
    );
    let groups = paper_groups(&layout);
    let p_empty = paper_empty_probability(&groups);
    let p_element = 0.25 / (1.0 - p_empty);
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut element_counts = [0usize; 49];
    let mut group_counts = [0usize; 5];
    for _ in 0..EPISODES {
        let mask = s.sample(&mut rng);
        assert!(!mask.is_all_off());
        for (e, on) in mask.bits().enumerate() {
            element_counts[e] += on as usize;
        }
        for (g, group) in groups.iter().enumerate() {
            group_counts[g] += group.iter().any(|&e| mask.get(e)) as usize;
        }
    }
    for (e, &c) in element_counts.iter().enumerate() {
        assert_frequency(&layout.elements[e].name, c, EPISODES, p_element);
    }
    for (g, &c) in group_counts.iter().enumerate() {
        let p_on = (1.0 - paper_group_empty(groups[g].len())) / (1.0 - p_empty);
        assert_frequency(&format!("group {g}"), c, EPISODES, p_on);
    }
}

#[test]
fn named_mode_sampler_picks_modes_by_weight_and_masks_equal_their_definitions() {
    let layout = h1_layout();
    let modes = [(NamedMode::ExBody, 1.0), (NamedMode::H2o, 2.0), (NamedMode::Head, 1.0)];
    let s = sampler(
        MaskSamplerConfig::NamedModes {
            modes: modes
                .iter()
                .map(|&(mode, weight)| WeightedMode { mode, weight })
                .collect(),
            keep_probability: None,
        },
        ModeSwitch::Never,
    );
    let definitions: Vec<CommandMask> = modes.iter().map(|(m, _)| m.mask(&layout).unwrap()).collect();
    let mut counts = [0usize; 3];
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    for _ in 0..EPISODES {
        let (mode, mask) = s.sample_with_mode(&mut rng);
        let which = definitions.iter().position(|d| *d == mask).expect("a defined mode");
        assert_eq!(mode, Some(modes[which].0));
        counts[which] += 1;
    }
    for (i, &c) in counts.iter().enumerate() {
        assert_frequency(modes[i].0.name(), c, EPISODES, modes[i].1 / 4.0);
    }
}

#[test]
fn paper_with_modes_draws_a_named_mode_with_its_probability_and_else_the_papers_mask() {
    let layout = h1_layout();
    let named = 0.3;
    let s = sampler(
        MaskSamplerConfig::PaperWithModes {
            mode_probability: 0.5,
            keep_probability: 0.5,
            named_probability: named,
            modes: [NamedMode::LeftHand, NamedMode::Head]
                .iter()
                .map(|&mode| WeightedMode { mode, weight: 1.0 })
                .collect(),
        },
        ModeSwitch::Never,
    );
    // An empty paper mask is redrawn from the mixture, so the named share is conditional on a
    // non-empty draw: 0.3 / (0.3 + 0.7 · (1 − p_empty)).
    let p_empty = paper_empty_probability(&paper_groups(&layout));
    let p_named = named / (named + (1.0 - named) * (1.0 - p_empty));
    let left_hand = NamedMode::LeftHand.mask(&layout).unwrap();
    let head = NamedMode::Head.mask(&layout).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    let (mut left_hand_count, mut head_count) = (0, 0);
    for _ in 0..EPISODES {
        let (mode, mask) = s.sample_with_mode(&mut rng);
        assert!(!mask.is_all_off());
        match mode {
            Some(NamedMode::LeftHand) => {
                assert_eq!(mask, left_hand);
                left_hand_count += 1;
            }
            Some(NamedMode::Head) => {
                assert_eq!(mask, head);
                head_count += 1;
            }
            Some(other) => panic!("{other:?} is not among the configured modes"),
            None => {}
        }
    }
    assert_frequency("left_hand", left_hand_count, EPISODES, p_named / 2.0);
    assert_frequency("head", head_count, EPISODES, p_named / 2.0);
}

#[test]
fn named_mode_sparsity_keeps_elements_with_the_configured_probability() {
    let layout = h1_layout();
    let modes = [NamedMode::OmniH2o, NamedMode::ExBody];
    let keep = 0.5;
    let s = sampler(
        MaskSamplerConfig::NamedModes {
            modes: modes.iter().map(|&mode| WeightedMode { mode, weight: 1.0 }).collect(),
            keep_probability: Some(keep),
        },
        ModeSwitch::Never,
    );
    let definitions: Vec<CommandMask> = modes.iter().map(|m| m.mask(&layout).unwrap()).collect();
    let p_nonempty: f64 = definitions
        .iter()
        .map(|d| 0.5 * (1.0 - (1.0 - keep).powi(d.count_on() as i32)))
        .sum();
    let mut counts = [0usize; 49];
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    for _ in 0..EPISODES {
        let mask = s.sample(&mut rng);
        assert!(!mask.is_all_off());
        assert!(definitions
            .iter()
            .any(|d| mask.bits().zip(d.bits()).all(|(m, d)| !m || d)));
        for (e, on) in mask.bits().enumerate() {
            counts[e] += on as usize;
        }
    }
    for (e, &c) in counts.iter().enumerate() {
        let in_modes = definitions.iter().filter(|d| d.get(e)).count() as f64;
        let p = in_modes * 0.5 * keep / p_nonempty;
        assert_frequency(&layout.elements[e].name, c, EPISODES, p);
    }
}

#[test]
fn mask_sampling_is_deterministic_for_a_seed() {
    let s = sampler(
        MaskSamplerConfig::Paper {
            mode_probability: 0.5,
            keep_probability: 0.5,
        },
        ModeSwitch::PerStep { probability: 0.3 },
    );
    let run = |seed| {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut mask = s.sample(&mut rng);
        let mut trace = vec![mask.clone()];
        for _ in 0..50 {
            s.maybe_switch(&mut mask, &mut rng);
            trace.push(mask.clone());
        }
        trace
    };
    assert_eq!(run(5), run(5));
    assert_ne!(run(5), run(6));
}

#[test]
fn mode_switches_happen_at_the_configured_rate() {
    let fixed = MaskSamplerConfig::Fixed { mode: NamedMode::Head };
    let steps = 20_000;
    for (switch, p) in [
        (ModeSwitch::PerStep { probability: 0.1 }, 0.1),
        (ModeSwitch::MeanInterval { steps: 50.0 }, 0.02),
        (ModeSwitch::Never, 0.0),
    ] {
        let s = sampler(fixed.clone(), switch.clone());
        assert_eq!(s.switch_probability(), p);
        let mut rng = ChaCha8Rng::seed_from_u64(14);
        let mut mask = s.sample(&mut rng);
        let switches = (0..steps).filter(|_| s.maybe_switch(&mut mask, &mut rng)).count();
        assert_frequency(&format!("{switch:?}"), switches, steps, p);
    }
}

#[test]
fn mask_config_parses_from_toml_and_rejects_bad_fields() {
    let config: MaskConfig = toml::from_str(
        r#"
        switch = { kind = "mean_interval", steps = 100.0 }
        [sampler]
        kind = "named_modes"
        modes = [{ mode = "h2o", weight = 2.0 }, { mode = "omnih2o" }]
        keep_probability = 0.5
        "#,
    )
    .unwrap();
    assert_eq!(
        config.sampler,
        MaskSamplerConfig::NamedModes {
            modes: vec![
                WeightedMode {
                    mode: NamedMode::H2o,
                    weight: 2.0
                },
                WeightedMode {
                    mode: NamedMode::OmniH2o,
                    weight: 1.0
                },
            ],
            keep_probability: Some(0.5),
        }
    );
    let default: MaskConfig = toml::from_str("").unwrap();
    assert_eq!(default, MaskConfig::default());
    assert!(toml::from_str::<MaskConfig>("[sampler]\nkind = \"paper\"\nmode_probabilty = 0.5").is_err());
    let bad = MaskConfig {
        sampler: MaskSamplerConfig::NamedModes {
            modes: vec![WeightedMode {
                mode: NamedMode::Head,
                weight: -1.0,
            }],
            keep_probability: None,
        },
        switch: ModeSwitch::Never,
    };
    let err = MaskSampler::new(&bad, &h1_layout()).unwrap_err();
    assert!(err.to_string().contains("mask.sampler.modes[0].weight"), "{err}");
    let zero = MaskConfig {
        sampler: MaskSamplerConfig::Paper {
            mode_probability: 0.0,
            keep_probability: 0.5,
        },
        switch: ModeSwitch::Never,
    };
    assert!(MaskSampler::new(&zero, &h1_layout()).is_err());
}

#[test]
fn modes_are_written_in_config_by_their_names() {
    for mode in NamedMode::ALL {
        let text = toml::to_string(&WeightedMode { mode, weight: 1.0 }).unwrap();
        assert!(text.contains(&format!("mode = \"{}\"", mode.name())), "{text}");
        assert_eq!(toml::from_str::<WeightedMode>(&text).unwrap().mode, mode);
    }
}

#[test]
fn modes_parse_from_their_names_in_any_case_and_unknown_names_list_the_known_ones() {
    for mode in NamedMode::ALL {
        assert_eq!(NamedMode::from_name(mode.name()), Some(mode));
        assert_eq!(mode.name().to_ascii_uppercase().parse::<NamedMode>(), Ok(mode));
    }
    assert_eq!(" omnih2o ".parse::<NamedMode>(), Ok(NamedMode::OmniH2o));
    let error = "omni".parse::<NamedMode>().unwrap_err().to_string();
    assert!(
        error.contains("'omni'") && error.contains("two_hands, head, full"),
        "{error}"
    );
}

#[test]
fn mask_round_trips_through_its_float_form() {
    let layout = h1_layout();
    let mask = NamedMode::H2o.mask(&layout).unwrap();
    let mut f = vec![0.0f32; 49];
    mask.write_f32(&mut f).unwrap();
    assert_eq!(CommandMask::from_f32(&f).unwrap(), mask);
    f[0] = 0.5;
    assert!(CommandMask::from_f32(&f).unwrap_err().to_string().contains("mask[0]"));
}

#[test]
fn a_non_finite_reference_is_an_error_naming_the_element() {
    let model = RobotModel::h1();
    let layout = CommandLayout::new(&model);
    let mut reference = reference_standing(&model);
    reference.q[11] = f64::NAN;
    let state = RobotState::default_standing(&model);
    let input = CommandInput {
        robot_root: &state.root,
        robot_q: &state.q,
        reference: &reference,
    };
    let err = write_command(&layout, &input, &mut [0.0; 95]).unwrap_err();
    assert!(err.to_string().contains("command element left_shoulder_pitch"), "{err}");
}
