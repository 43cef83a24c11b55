//! Benchmark: the pure per-step work of one environment (teacher and student observations and the
//! reward), against forward kinematics of the same state measured in the same run.
//!
//! `cargo run --release -p hover-core --example env_core_speed`

use std::hint::black_box;
use std::time::Instant;

use hover_core::command::NamedMode;
use hover_core::math::{DQuat, DVec3};
use hover_core::obs::{KeypointStates, KeypointView, StudentInput, StudentLayout, TeacherInput, TeacherLayout};
use hover_core::reward::{FootEvent, FootState, RewardConfig, RewardFunction, RewardInput};
use hover_core::robot::RobotModel;
use hover_core::state::{MotionFrame, RobotState};

const STEPS: usize = 200_000;

fn main() {
    let model = RobotModel::h1();
    let state = RobotState::default_standing(&model);
    let reference = MotionFrame::from_state(&model, &state);
    let keypoints = KeypointStates::from_state(&model, &state);
    let teacher = TeacherLayout::new(&model).expect("H1 teacher layout");
    let student = StudentLayout::new(&model);
    let mask = NamedMode::OmniH2o
        .mask(&student.command)
        .expect("H1 has the OmniH2O keypoints");
    let history = student.new_history();
    let reward = RewardFunction::new(&RewardConfig::default(), &model).expect("default reward config");
    let action = vec![0.0f32; model.num_joints()];
    let foot = FootState {
        contact_force: DVec3::new(0.0, 0.0, 300.0),
        linear_velocity: DVec3::ZERO,
        rotation: DQuat::IDENTITY,
        height: 0.05,
    };
    let feet = vec![foot; model.feet.len()];
    let events = vec![
        FootEvent {
            in_contact: true,
            ..FootEvent::default()
        };
        model.feet.len()
    ];
    let mut teacher_obs = vec![0.0f32; teacher.teacher.len()];
    let mut student_obs = vec![0.0f32; student.student.len()];

    let start = Instant::now();
    for _ in 0..STEPS {
        let teacher_input = TeacherInput {
            robot_root: &state.root,
            robot: keypoints.view(),
            reference: KeypointView::of_reference(&reference),
            last_action: &action,
        };
        teacher
            .write_teacher(&teacher_input, &mut teacher_obs)
            .expect("teacher");
        let student_input = StudentInput {
            robot: &state,
            reference: &reference,
            mask: &mask,
            last_action: &action,
            history: &history,
        };
        student
            .write_student(&student_input, &mut student_obs)
            .expect("student");
        let reward_input = RewardInput {
            robot: &state,
            previous_qd: &state.qd,
            robot_keypoints: keypoints.view(),
            reference: &reference,
            torques: &state.qd,
            action: &action,
            previous_action: &action,
            feet: &feet,
            foot_events: &events,
            terminated: false,
            dt: 0.02,
        };
        black_box(reward.compute(&reward_input, 1.0).expect("reward"));
        black_box((&teacher_obs, &student_obs));
    }
    let step_us = start.elapsed().as_secs_f64() / STEPS as f64 * 1e6;

    let start = Instant::now();
    for _ in 0..STEPS {
        black_box(KeypointStates::from_state(&model, black_box(&state)));
    }
    let kinematics_us = start.elapsed().as_secs_f64() / STEPS as f64 * 1e6;
    println!(
        "observations + reward: {step_us:.2} µs per env step; forward kinematics: {kinematics_us:.2} µs; ratio {:.2}",
        step_us / kinematics_us
    );
}
