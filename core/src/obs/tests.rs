use std::collections::BTreeMap;
use std::f64::consts::FRAC_PI_2;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::*;
use crate::command::{write_masked_command, CommandInput, CommandLayout, CommandMask, NamedMode};
use crate::kinematics::Twist;
use crate::math::{quat_from_rpy, DQuat, DVec3, Pose};
use crate::randomization::EpisodeRandomization;
use crate::robot::RobotModel;
use crate::state::{MotionFrame, RobotState};

fn close(a: &[f32], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (*x as f64 - y).abs() < 1e-6)
}

#[test]
fn h1_layouts_have_the_official_sizes() {
    let model = RobotModel::h1();
    let teacher = TeacherLayout::new(&model).unwrap();
    assert_eq!(teacher.teacher.len(), 913);
    assert_eq!(teacher.teacher.range("last_action"), Some(894..913));
    assert_eq!(teacher.teacher.range("diff_positions"), Some(342..411));
    assert_eq!(teacher.critic.len(), 913 + 74);
    let student = StudentLayout::new(&model);
    assert_eq!(student.student.len(), 1782);
    assert_eq!(student.proprioception.len(), 44);
    assert_eq!(student.student.range("command"), Some(44..139));
    assert_eq!(student.student.range("mask"), Some(139..188));
    assert_eq!(student.student.range("last_action"), Some(188..207));
    assert_eq!(student.student.range("history"), Some(207..1782));
    assert_eq!(student.new_history().frame_len(), 63);
    let mask = student.command.mask_layout();
    assert_eq!((mask.len(), mask.slices[48].name.as_str()), (49, "root_height"));
    let table = student.student.to_markdown();
    assert!(
        table.contains("| history | 207 | 1575 |") && table.contains("| total | | 1782 |"),
        "{table}"
    );
    let json = serde_json::to_string(&teacher.critic).unwrap();
    assert_eq!(serde_json::from_str::<ObsLayout>(&json).unwrap(), teacher.critic);
}

/// A robot at (1, 2, 0.9) facing +y, every keypoint at the root except keypoint 1, 1 m along world +x;
/// all turned like the root, moving along world +x and spinning about +z.
fn yawed_robot() -> (Pose, KeypointStates) {
    let root = Pose::new(DVec3::new(1.0, 2.0, 0.9), DQuat::from_rotation_z(FRAC_PI_2));
    let n = 23;
    let mut positions = vec![root.translation; n];
    positions[1] += DVec3::X;
    let states = KeypointStates {
        positions,
        rotations: vec![root.rotation; n],
        linear_velocities: vec![DVec3::X; n],
        angular_velocities: vec![DVec3::Z; n],
    };
    (root, states)
}

#[test]
fn teacher_observation_matches_hand_computed_entries() {
    let model = RobotModel::h1();
    let layout = TeacherLayout::new(&model).unwrap();
    let (root, robot) = yawed_robot();
    // The reference is 1 m further along world +x and turned a further 30° about z.
    let reference = KeypointStates {
        positions: robot.positions.iter().map(|p| *p + DVec3::X).collect(),
        rotations: vec![DQuat::from_rotation_z(FRAC_PI_2 + 30f64.to_radians()); 23],
        linear_velocities: vec![DVec3::ZERO; 23],
        angular_velocities: vec![DVec3::ZERO; 23],
    };
    let action: Vec<f32> = (0..19).map(|i| i as f32 * 0.1).collect();
    let mut out = vec![0.0f32; 913];
    let input = TeacherInput {
        robot_root: &root,
        robot: robot.view(),
        reference: reference.view(),
        last_action: &action,
    };
    layout.write_teacher(&input, &mut out).unwrap();
    let at = |name: &str| layout.teacher.slice(name).unwrap().start;
    // Keypoint 1 is the first body position: world +x is (0, −1, 0) in the heading frame.
    assert!(close(&out[at("body_positions")..][..3], &[0.0, -1.0, 0.0]));
    assert!(close(&out[at("body_positions") + 3..][..3], &[0.0, 0.0, 0.0]));
    // Rotations equal to the heading: identity, tan-norm (1, 0, 0, 0, 0, 1).
    assert!(close(
        &out[at("body_rotations")..][..6],
        &[1.0, 0.0, 0.0, 0.0, 0.0, 1.0]
    ));
    assert!(close(&out[at("body_linear_velocities")..][..3], &[0.0, -1.0, 0.0]));
    assert!(close(&out[at("body_angular_velocities")..][..3], &[0.0, 0.0, 1.0]));
    assert!(close(&out[at("diff_positions")..][..3], &[0.0, -1.0, 0.0]));
    let (s, c) = 30f64.to_radians().sin_cos();
    assert!(close(&out[at("diff_rotations")..][..6], &[c, s, 0.0, 0.0, 0.0, 1.0]));
    assert!(close(&out[at("diff_linear_velocities")..][..3], &[0.0, 1.0, 0.0]));
    assert!(close(&out[at("diff_angular_velocities")..][..3], &[0.0, 0.0, -1.0]));
    // Reference keypoint 0 is 1 m along world +x of the robot root; keypoint 1 is 2 m.
    assert!(close(
        &out[at("reference_positions")..][..6],
        &[0.0, -1.0, 0.0, 0.0, -2.0, 0.0]
    ));
    assert!(close(
        &out[at("reference_rotations")..][..6],
        &[c, s, 0.0, 0.0, 0.0, 1.0]
    ));
    assert_eq!(&out[894..913], &action[..]);
}

#[test]
fn critic_appends_the_privileged_terms() {
    let model = RobotModel::h1();
    let layout = TeacherLayout::new(&model).unwrap();
    let (root, robot) = yawed_robot();
    let action = vec![0.0f32; 19];
    let input = TeacherInput {
        robot_root: &root,
        robot: robot.view(),
        reference: robot.view(),
        last_action: &action,
    };
    let mut dr = EpisodeRandomization::identity(&model);
    dr.friction_scale = 0.8;
    dr.kd_scales[18] = 1.2;
    dr.control_delay_steps = 2;
    let forces = [DVec3::new(10.0, 0.0, 300.0), DVec3::ZERO];
    let privileged = PrivilegedInput {
        randomization: &dr,
        feet_contact_forces: &forces,
        robot_root: &root,
        root_linear_velocity: DVec3::new(0.0, 1.0, 0.0),
    };
    let mut critic = vec![0.0f32; layout.critic.len()];
    layout.write_critic(&input, &privileged, &mut critic).unwrap();
    let mut teacher = vec![0.0f32; 913];
    layout.write_teacher(&input, &mut teacher).unwrap();
    assert_eq!(&critic[..913], &teacher[..]);
    let at = |name: &str| layout.critic.range(name).unwrap();
    assert!(close(&critic[at("friction_scale")], &[0.8]));
    assert!(close(&critic[at("mass_scales")], &[1.0; 20]));
    assert!(close(&critic[at("kd_scales")][18..], &[1.2]));
    assert!(close(&critic[at("control_delay_steps")], &[2.0]));
    // Forces in the heading frame: world +x becomes −y for a robot facing +y.
    assert!(close(
        &critic[at("feet_contact_forces")],
        &[0.0, -10.0, 300.0, 0.0, 0.0, 0.0]
    ));
    assert!(close(&critic[at("root_height")], &[0.9]));
    // Moving along world +y while facing +y: forward in the root frame.
    assert!(close(&critic[at("root_linear_velocity")], &[1.0, 0.0, 0.0]));
}

#[test]
fn projected_gravity_of_known_tilts() {
    let (s, c) = 30f64.to_radians().sin_cos();
    let pitched = projected_gravity(quat_from_rpy(0.0, 30f64.to_radians(), 0.0));
    assert!((pitched - DVec3::new(s, 0.0, -c)).length() < 1e-12, "{pitched}");
    let rolled = projected_gravity(quat_from_rpy(30f64.to_radians(), 0.0, 1.0));
    assert!((rolled - DVec3::new(0.0, -s, -c)).length() < 1e-12, "{rolled}");
}

#[test]
fn proprioception_matches_hand_computed_entries() {
    let model = RobotModel::h1();
    let layout = StudentLayout::new(&model);
    let mut state = RobotState::default_standing(&model);
    state.q.iter_mut().for_each(|q| *q += 0.1);
    state.qd = (0..19).map(|i| i as f64).collect();
    state.root.rotation = DQuat::from_rotation_z(FRAC_PI_2);
    state.root_twist = Twist {
        linear: DVec3::ZERO,
        angular: DVec3::new(1.0, 0.0, 0.0),
    };
    let mut out = vec![0.0f32; 44];
    layout.write_proprioception(&state, &mut out).unwrap();
    assert!(close(&out[..19], &[0.1; 19]));
    assert!(close(&out[19..38], &state.qd));
    // World +x angular velocity seen from a root facing +y: about its −y axis.
    assert!(close(&out[38..41], &[0.0, -1.0, 0.0]));
    assert!(close(&out[41..44], &[0.0, 0.0, -1.0]));
}

#[test]
fn history_shifts_newest_first_and_wraps() {
    let mut h = ProprioHistory::new(3, 2, 1);
    assert_eq!(h.flat_len(), 9);
    for i in 1..=4 {
        let v = i as f32;
        h.push(&[v, v], &[-v]).unwrap();
    }
    let mut out = vec![0.0f32; 9];
    h.write_newest_first(&mut out).unwrap();
    assert_eq!(out, [4.0, 4.0, -4.0, 3.0, 3.0, -3.0, 2.0, 2.0, -2.0]);
    assert_eq!(h.frame(0), Some(&[4.0, 4.0, -4.0][..]));
    assert_eq!(h.frame(3), None);
    h.fill(&[7.0, 8.0], &[9.0]).unwrap();
    h.push(&[1.0, 1.0], &[1.0]).unwrap();
    h.write_newest_first(&mut out).unwrap();
    assert_eq!(out, [1.0, 1.0, 1.0, 7.0, 8.0, 9.0, 7.0, 8.0, 9.0]);
    h.clear();
    h.write_newest_first(&mut out).unwrap();
    assert!(out.iter().all(|&v| v == 0.0));
    assert!(h
        .push(&[1.0], &[1.0])
        .unwrap_err()
        .to_string()
        .contains("history proprioception"));
}

#[test]
fn history_written_newest_first_is_its_frames_by_age_at_every_ring_position() {
    let mut h = ProprioHistory::new(4, 2, 1);
    let mut out = vec![0.0f32; h.flat_len()];
    for i in 1..=9 {
        let v = i as f32;
        h.push(&[v, 2.0 * v], &[-v]).unwrap();
        h.write_newest_first(&mut out).unwrap();
        let by_age: Vec<f32> = (0..h.capacity())
            .flat_map(|age| h.frame(age).unwrap().to_vec())
            .collect();
        assert_eq!(out, by_age, "after {i} pushes");
        assert_eq!(&out[..3], &[v, 2.0 * v, -v]);
    }
}

#[test]
fn a_history_window_reads_as_its_head_and_the_ring_newest_first_after_every_push_and_fill() {
    // 400 pushes move the kept frames to the buffer's end several times; fills come between.
    let layout = StudentLayout::new(&RobotModel::h1());
    let mut window = HistoryWindow::new(&layout);
    let mut ring = layout.new_history();
    let proprio_len = layout.proprioception.len();
    let action_len = ring.frame_len() - proprio_len;
    let head_len = layout.head_len();
    assert_eq!(head_len, 207);
    let mut expected = vec![0.0f32; layout.student.len()];
    assert_eq!(window.observation(), &expected[..], "a new window is all zeros");
    for step in 0..400 {
        let v = step as f32;
        let proprio: Vec<f32> = (0..proprio_len).map(|i| v + i as f32 / 100.0).collect();
        let action: Vec<f32> = (0..action_len).map(|i| -v - i as f32 / 100.0).collect();
        if step % 170 == 3 {
            window.fill(&proprio, &action).unwrap();
            ring.fill(&proprio, &action).unwrap();
        } else {
            window.push(&proprio, &action).unwrap();
            ring.push(&proprio, &action).unwrap();
        }
        let head: Vec<f32> = (0..head_len).map(|i| 1000.0 * v + i as f32).collect();
        window.head_mut().copy_from_slice(&head);
        expected[..head_len].copy_from_slice(&head);
        ring.write_newest_first(&mut expected[head_len..]).unwrap();
        assert_eq!(window.observation(), &expected[..], "after step {step}");
        assert_eq!(window.observation_mut().len(), expected.len());
    }
    let before = window.observation().to_vec();
    let err = window
        .push(&vec![f32::NAN; proprio_len], &vec![0.0; action_len])
        .unwrap_err();
    assert!(err.to_string().contains("history proprioception"), "{err}");
    assert!(window.fill(&vec![0.0; proprio_len], &[0.0]).is_err());
    assert_eq!(window.observation(), &before[..], "a refused frame changes nothing");
}

#[test]
fn history_refuses_a_non_finite_frame_and_keeps_its_frames() {
    // The student's writer checks only the slices before the history, on the strength of this refusal.
    let mut h = ProprioHistory::new(2, 2, 1);
    h.push(&[1.0, 1.0], &[1.0]).unwrap();
    for (proprio, action, field) in [
        ([f32::NAN, 0.0], [0.0], "history proprioception"),
        ([0.0, 0.0], [f32::INFINITY], "history action"),
    ] {
        let err = h.push(&proprio, &action).unwrap_err().to_string();
        assert!(err.contains(field), "{err}");
        assert!(h.fill(&proprio, &action).is_err());
    }
    let mut out = vec![0.0f32; 6];
    h.write_newest_first(&mut out).unwrap();
    assert_eq!(out, [1.0, 1.0, 1.0, 0.0, 0.0, 0.0]);
}

#[test]
fn student_observation_concatenates_its_parts() {
    let model = RobotModel::h1();
    let layout = StudentLayout::new(&model);
    let mut state = RobotState::default_standing(&model);
    state.root.rotation = quat_from_rpy(0.1, -0.2, 0.7);
    state.qd[4] = 0.3;
    let mut reference = MotionFrame::from_state(&model, &state);
    reference.q[12] += 0.4;
    let mask = NamedMode::ExBody.mask(&layout.command).unwrap();
    let action: Vec<f32> = (0..19).map(|i| i as f32).collect();
    let mut history = layout.new_history();
    let mut proprio = vec![0.0f32; 44];
    layout.write_proprioception(&state, &mut proprio).unwrap();
    history.push(&proprio, &action).unwrap();
    let mut out = vec![0.0f32; 1782];
    let input = StudentInput {
        robot: &state,
        reference: &reference,
        mask: &mask,
        last_action: &action,
        history: &history,
    };
    layout.write_student(&input, &mut out).unwrap();
    let at = |name: &str| layout.student.range(name).unwrap();
    assert_eq!(&out[..44], &proprio[..]);
    let mut command = vec![0.0f32; 95];
    let command_input = CommandInput::new(&state, &reference);
    write_masked_command(&CommandLayout::new(&model), &command_input, &mask, &mut command).unwrap();
    assert_eq!(&out[at("command")], &command[..]);
    assert!((out[at("command")][69 + 12] - 0.4).abs() < 1e-6);
    assert_eq!(out[at("mask")].iter().filter(|&&b| b == 1.0).count(), 16);
    assert_eq!(&out[at("last_action")], &action[..]);
    let history_slice = &out[at("history")];
    assert_eq!(&history_slice[..44], &proprio[..]);
    assert_eq!(&history_slice[44..63], &action[..]);
    assert!(history_slice[63..].iter().all(|&v| v == 0.0));
}

#[test]
fn observation_noise_touches_only_its_slices_within_its_amplitude() {
    let model = RobotModel::h1();
    let layout = StudentLayout::new(&model);
    let scales: BTreeMap<String, f64> = [("projected_gravity".to_string(), 0.05)].into();
    let noise = ObsNoise::new(&layout.student, &scales).unwrap();
    let mut obs = vec![1.0f32; 1782];
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    noise.apply(&mut obs, &mut rng).unwrap();
    let gravity = layout.student.range("projected_gravity").unwrap();
    for (i, v) in obs.iter().enumerate() {
        if gravity.contains(&i) {
            assert!((v - 1.0).abs() <= 0.05 + 1e-6 && *v != 1.0, "{i}: {v}");
        } else {
            assert_eq!(*v, 1.0, "{i}");
        }
    }
    // A value within the noise of f32::MAX overflows: an error naming the slice, not an infinity.
    let mut huge = vec![0.0f32; 1782];
    huge[gravity.clone()].fill(f32::MAX);
    let large: BTreeMap<String, f64> = [("projected_gravity".to_string(), 1e38)].into();
    let overflowing = ObsNoise::new(&layout.student, &large).unwrap();
    let err = (0..64)
        .find_map(|_| overflowing.apply(&mut huge, &mut rng).err())
        .expect("an overflow within 64 draws");
    assert!(err.to_string().contains("projected_gravity"), "{err}");
    let unknown: BTreeMap<String, f64> = [("gravity".to_string(), 0.05)].into();
    let err = ObsNoise::new(&layout.student, &unknown).unwrap_err();
    assert!(err.to_string().contains("observation_noise.scales.gravity"), "{err}");
    assert!(ObsNoise::none(&layout.student).is_none());
}

/// An environment sets each episode's noise in place; whatever the scales before, the result is the
/// noise `ObsNoise::new` makes of the new scales, and bad scales are refused as `new` refuses them.
#[test]
fn observation_noise_set_in_place_is_the_noise_made_afresh() {
    let layout = StudentLayout::new(&RobotModel::h1()).student;
    let scales = |entries: &[(&str, f64)]| -> BTreeMap<String, f64> {
        entries.iter().map(|&(name, scale)| (name.to_string(), scale)).collect()
    };
    let sequence = [
        scales(&[("projected_gravity", 0.05), ("joint_velocities", 0.5)]),
        scales(&[("projected_gravity", 0.01), ("joint_velocities", 0.25)]),
        scales(&[("projected_gravity", 0.01)]),
        scales(&[("projected_gravity", 0.0), ("joint_velocities", 0.25)]),
        scales(&[]),
        scales(&[("joint_positions", 0.01), ("joint_velocities", 0.25)]),
    ];
    let mut noise = ObsNoise::none(&layout);
    for scales in &sequence {
        noise.set(&layout, scales).unwrap();
        assert_eq!(noise, ObsNoise::new(&layout, scales).unwrap(), "{scales:?}");
    }
    for bad in [
        scales(&[("gravity", 0.05), ("joint_velocities", 0.25)]),
        scales(&[("joint_positions", -0.01), ("joint_velocities", 0.25)]),
    ] {
        assert_eq!(noise.set(&layout, &bad), Err(ObsNoise::new(&layout, &bad).unwrap_err()));
    }
}

#[test]
fn teacher_layout_requires_the_root_as_first_keypoint() {
    let mut model = RobotModel::h1();
    model.keypoints.swap(0, 1);
    assert!(TeacherLayout::new(&model)
        .unwrap_err()
        .to_string()
        .contains("keypoints[0]"));
}

#[test]
fn teacher_input_of_the_wrong_size_is_an_error() {
    let model = RobotModel::h1();
    let layout = TeacherLayout::new(&model).unwrap();
    let (root, robot) = yawed_robot();
    let mut short = robot.clone();
    short.rotations.pop();
    let input = TeacherInput {
        robot_root: &root,
        robot: robot.view(),
        reference: short.view(),
        last_action: &[0.0; 19],
    };
    let err = layout.write_teacher(&input, &mut [0.0; 913]).unwrap_err();
    assert!(err.to_string().contains("reference.rotations"), "{err}");
}

#[test]
fn non_finite_inputs_are_errors_naming_the_slice() {
    let model = RobotModel::h1();
    let layout = TeacherLayout::new(&model).unwrap();
    let (root, robot) = yawed_robot();
    let mut reference = robot.clone();
    reference.positions[2].y = f64::NAN;
    let input = TeacherInput {
        robot_root: &root,
        robot: robot.view(),
        reference: reference.view(),
        last_action: &[0.0; 19],
    };
    let err = layout.write_teacher(&input, &mut [0.0; 913]).unwrap_err();
    // World y of keypoint 2 is its heading-frame x for a robot facing +y.
    assert!(
        err.to_string().contains("teacher observation diff_positions[6]"),
        "{err}"
    );

    let student = StudentLayout::new(&model);
    let mut state = RobotState::default_standing(&model);
    state.qd[3] = f64::INFINITY;
    let err = student.write_proprioception(&state, &mut [0.0; 44]).unwrap_err();
    assert!(err.to_string().contains("joint_velocities[3]"), "{err}");

    // The student's writer checks the slices before the history itself.
    let state = RobotState::default_standing(&model);
    let mut reference = MotionFrame::from_state(&model, &state);
    reference.q[3] = f64::NAN;
    let mask = CommandMask::all(student.command.num_elements());
    let input = StudentInput {
        robot: &state,
        reference: &reference,
        mask: &mask,
        last_action: &[0.0; 19],
        history: &student.new_history(),
    };
    let err = student.write_student(&input, &mut [0.0; 1782]).unwrap_err();
    assert!(err.to_string().contains("command"), "{err}");
}

#[test]
fn all_finite_finds_a_nan_or_an_infinity_anywhere() {
    let mut values = vec![1.0f32; 37];
    assert!(super::all_finite(&values));
    for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
        for at in [0, 17, 36] {
            values[at] = bad;
            assert!(!super::all_finite(&values), "{bad} at {at}");
            values[at] = 1.0;
        }
    }
    assert!(super::all_finite(&[]));
}
