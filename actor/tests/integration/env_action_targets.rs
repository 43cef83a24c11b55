//! Targets around the reference: a zero action follows the motion's next frame, and the environment's
//! `reference_action` turns such an action into the default-pose action with the same targets (the
//! student's DAgger label).

use std::sync::Arc;

use hover_actor::env::{ActionTargets, EnvConfig, ObservationSet, VecEnv};
use hover_core::command::CommandMask;
use hover_core::motion::builtin;
use hover_core::randomization::RandomizationConfig;
use hover_core::robot::RobotModel;

const CLIP: &str = "wave_left_0";

fn env(action: ActionTargets) -> VecEnv {
    let config = EnvConfig {
        num_envs: 1,
        seed: 3,
        action,
        observations: ObservationSet {
            reference_action: true,
            ..ObservationSet::default()
        },
        randomization: RandomizationConfig::off(),
        ..EnvConfig::default()
    };
    let library = Arc::new(builtin::library());
    let clip = library.index_of(CLIP).unwrap();
    let mut env = VecEnv::new(&RobotModel::h1(), &config, library).unwrap();
    env.begin_episode(0, clip, 1.0, CommandMask::all(49)).unwrap();
    env
}

#[test]
fn reference_action_is_the_next_reference_frame_in_default_pose_units() {
    let env = env(ActionTargets::Reference);
    let model = RobotModel::h1();
    // The episode starts at 1.0 s of the clip; the first action acts until 1.02 s.
    let next = builtin::library().by_name(CLIP).unwrap().sample(1.0 + 0.02);
    for (j, joint) in model.joints.iter().enumerate() {
        let expected = (next.q[j] - joint.default_position) / 0.25;
        let got = f64::from(env.buffers().reference_action[j]);
        assert!((got - expected).abs() < 1e-5, "joint {j}: {got} vs {expected}");
    }
}

#[test]
fn an_action_around_the_reference_equals_its_default_pose_label() {
    let mut around_reference = env(ActionTargets::Reference);
    let mut around_default = env(ActionTargets::DefaultPose);
    let n = around_reference.num_actions();
    for step in 0..10 {
        let action: Vec<f32> = (0..n).map(|j| 0.3 * ((j + step) as f32).sin()).collect();
        let label: Vec<f32> = action
            .iter()
            .zip(&around_reference.buffers().reference_action)
            .map(|(a, r)| a + r)
            .collect();
        around_reference.step(&action).unwrap();
        around_default.step(&label).unwrap();
        let (a, b) = (around_reference.robot_state(0), around_default.robot_state(0));
        for (qa, qb) in a.q.iter().zip(&b.q) {
            assert!((qa - qb).abs() < 1e-4, "step {step}: {qa} vs {qb}");
        }
    }
}

#[test]
fn a_zero_action_tracks_the_reference_better_around_it_than_around_the_default_pose() {
    let joint_error = |action: ActionTargets| {
        let mut env = env(action);
        let zeros = vec![0.0; env.num_actions()];
        for _ in 0..10 {
            env.step(&zeros).unwrap();
        }
        let (robot, reference) = (env.robot_state(0), env.reference(0));
        robot
            .q
            .iter()
            .zip(&reference.q)
            .map(|(a, b)| (a - b).abs())
            .sum::<f64>()
    };
    let (around_reference, around_default) = (
        joint_error(ActionTargets::Reference),
        joint_error(ActionTargets::DefaultPose),
    );
    assert!(
        around_reference < 0.5 * around_default,
        "summed joint error after 0.2 s: {around_reference} around the reference, {around_default} around the default pose"
    );
}
