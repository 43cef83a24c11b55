//! State contracts of the simulator: set/get round trips, agreement with core's forward kinematics.

use hover_actor::sim::{Engine, PhysicsParams, SimConfig, Simulator};
use hover_core::kinematics::{self, Twist};
use hover_core::math::{quat_from_rpy, DVec3, Pose};
use hover_core::robot::RobotModel;
use hover_core::state::RobotState;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn random_state(model: &RobotModel, rng: &mut ChaCha8Rng) -> RobotState {
    let mut v3 = |scale: f64| {
        DVec3::new(
            rng.random_range(-scale..scale),
            rng.random_range(-scale..scale),
            rng.random_range(-scale..scale),
        )
    };
    let translation = v3(1.0) + DVec3::new(0.0, 0.0, 2.0);
    let linear = v3(1.0);
    let angular = v3(2.0);
    RobotState {
        root: Pose::new(
            translation,
            quat_from_rpy(
                rng.random_range(-3.0..3.0),
                rng.random_range(-1.5..1.5),
                rng.random_range(-3.0..3.0),
            ),
        ),
        root_twist: Twist { linear, angular },
        q: model
            .joints
            .iter()
            .map(|j| rng.random_range(j.lower..=j.upper))
            .collect(),
        qd: model.joints.iter().map(|_| rng.random_range(-3.0..3.0)).collect(),
    }
}

use crate::sim_support::{build, engines};

fn sim(engine: Engine, model: &RobotModel) -> Box<dyn Simulator> {
    build(engine, model, &SimConfig::default(), &PhysicsParams::nominal(model))
}

#[test]
fn set_state_then_state_round_trips_to_f32_precision() {
    for engine in engines("set_state_then_state_round_trips_to_f32_precision") {
        round_trips(engine);
    }
}

fn round_trips(engine: Engine) {
    let model = RobotModel::h1();
    let mut sim = sim(engine, &model);
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for _ in 0..20 {
        let state = random_state(&model, &mut rng);
        sim.set_state(&state).unwrap();
        let back = sim.state();
        assert!(
            (back.root.translation - state.root.translation).length() < 1e-6,
            "root position"
        );
        assert!(
            back.root.rotation.angle_between(state.root.rotation) < 1e-3,
            "root rotation"
        );
        assert!(
            (back.root_twist.linear - state.root_twist.linear).length() < 1e-5,
            "root linear velocity {} vs {}",
            back.root_twist.linear,
            state.root_twist.linear
        );
        assert!(
            (back.root_twist.angular - state.root_twist.angular).length() < 1e-5,
            "root angular velocity"
        );
        for j in 0..model.num_joints() {
            assert!((back.q[j] - state.q[j]).abs() < 1e-6, "q[{j}]");
            assert!((back.qd[j] - state.qd[j]).abs() < 1e-6, "qd[{j}]");
        }
    }
}

#[test]
fn body_poses_and_twists_match_core_kinematics() {
    let model = RobotModel::h1();
    let mut sim = sim(Engine::Rapier, &model);
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for _ in 0..20 {
        let state = random_state(&model, &mut rng);
        sim.set_state(&state).unwrap();
        poses_match(&model, &state, &sim.body_poses(), &sim.body_twists());
    }
}

/// MuJoCo's poses and twists are the model's kinematics of its state by construction; what must match is
/// MuJoCo's own forward kinematics of the generated MJCF (its `xpos`, `xquat` and body velocities).
#[cfg(feature = "mujoco")]
#[test]
fn mujoco_body_frames_match_core_kinematics() {
    let model = RobotModel::h1();
    let mut sim =
        hover_actor::sim::MujocoSim::new(&model, &SimConfig::default(), &PhysicsParams::nominal(&model)).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for _ in 0..20 {
        let state = random_state(&model, &mut rng);
        sim.set_state(&state).unwrap();
        let (poses, twists) = sim.mujoco_body_frames();
        poses_match(&model, &state, &poses, &twists);
    }
}

#[test]
fn engine_body_frames_are_the_models_kinematics_of_the_stepped_state() {
    let model = RobotModel::h1();
    let params = PhysicsParams::nominal(&model);
    for engine in engines("engine_body_frames_are_the_models_kinematics_of_the_stepped_state") {
        let mut sim = build(engine, &model, &SimConfig::default(), &params);
        let (mut poses, mut twists) = (Vec::new(), Vec::new());
        for step in 0..60 {
            let targets: Vec<f64> = model
                .joints
                .iter()
                .enumerate()
                .map(|(j, joint)| joint.default_position + 0.3 * (0.1 * step as f64 + j as f64).sin())
                .collect();
            sim.step_control(&targets).unwrap();
            if step == 30 {
                sim.apply_root_push(DVec3::new(0.5, 0.2, 0.0)).unwrap();
            }
            if !sim.engine_body_frames_into(&mut poses, &mut twists) {
                assert!(
                    poses.is_empty() && twists.is_empty(),
                    "{engine}: frames written and refused"
                );
                continue;
            }
            let state = sim.state();
            let expected = kinematics::body_poses(&model, &state.root, &state.q);
            let expected_twists = kinematics::body_twists(&model, &expected, state.root_twist, &state.qd);
            for (b, body) in model.bodies.iter().enumerate() {
                let errors = [
                    (poses[b].translation - expected[b].translation).length(),
                    // Components, not the angle: an arccosine near 1 cannot resolve below 1e-8 rad.
                    (poses[b].rotation - expected[b].rotation)
                        .length()
                        .min((poses[b].rotation + expected[b].rotation).length()),
                    (twists[b].linear - expected_twists[b].linear).length(),
                    (twists[b].angular - expected_twists[b].angular).length(),
                ];
                assert!(
                    errors.iter().all(|e| *e < 1e-9),
                    "{engine}, step {step}, {}: position, rotation (quaternion), linear and angular velocity off by {errors:?}",
                    body.name
                );
            }
        }
    }
}

fn poses_match(model: &RobotModel, state: &RobotState, poses: &[Pose], twists: &[Twist]) {
    {
        let expected = kinematics::body_poses(model, &state.root, &state.q);
        let expected_twists = kinematics::body_twists(model, &expected, state.root_twist, &state.qd);
        for (b, body) in model.bodies.iter().enumerate() {
            let position_error = (poses[b].translation - expected[b].translation).length();
            let rotation_error = poses[b].rotation.angle_between(expected[b].rotation);
            assert!(
                position_error < 1e-3,
                "{}: position off by {position_error} m",
                body.name
            );
            assert!(
                rotation_error < 1e-3,
                "{}: rotation off by {rotation_error} rad",
                body.name
            );
            let linear_error = (twists[b].linear - expected_twists[b].linear).length();
            let angular_error = (twists[b].angular - expected_twists[b].angular).length();
            assert!(
                linear_error < 1e-3,
                "{}: linear velocity off by {linear_error}",
                body.name
            );
            assert!(
                angular_error < 1e-3,
                "{}: angular velocity off by {angular_error}",
                body.name
            );
        }
    }
}
