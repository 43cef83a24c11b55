use crate::math::{quat_from_rpy, DQuat, DVec3};
use crate::obs::KeypointStates;
use crate::robot::RobotModel;
use crate::state::{MotionFrame, RobotState};

use super::*;

const DT: f64 = 0.02;

/// A robot exactly on its reference, standing still with both feet loaded: no penalty, full task reward.
struct Scene {
    model: RobotModel,
    robot: RobotState,
    previous_qd: Vec<f64>,
    keypoints: KeypointStates,
    reference: MotionFrame,
    torques: Vec<f64>,
    action: Vec<f32>,
    previous_action: Vec<f32>,
    feet: Vec<FootState>,
    events: Vec<FootEvent>,
    terminated: bool,
}

impl Scene {
    fn new() -> Scene {
        let model = RobotModel::h1();
        let robot = RobotState::default_standing(&model);
        let reference = MotionFrame::from_state(&model, &robot);
        let keypoints = KeypointStates::from_state(&model, &robot);
        let foot = FootState {
            contact_force: DVec3::new(0.0, 0.0, 300.0),
            linear_velocity: DVec3::ZERO,
            rotation: DQuat::IDENTITY,
            height: 0.05,
        };
        let event = FootEvent {
            in_contact: true,
            ..FootEvent::default()
        };
        Scene {
            previous_qd: vec![0.0; 19],
            torques: vec![0.0; 19],
            action: vec![0.0; 19],
            previous_action: vec![0.0; 19],
            feet: vec![foot; 2],
            events: vec![event; 2],
            terminated: false,
            model,
            robot,
            keypoints,
            reference,
        }
    }

    fn compute_with(&self, config: &RewardConfig, penalty_scale: f64) -> RewardBreakdown {
        let input = RewardInput {
            robot: &self.robot,
            previous_qd: &self.previous_qd,
            robot_keypoints: self.keypoints.view(),
            reference: &self.reference,
            torques: &self.torques,
            action: &self.action,
            previous_action: &self.previous_action,
            feet: &self.feet,
            foot_events: &self.events,
            terminated: self.terminated,
            dt: DT,
        };
        RewardFunction::new(config, &self.model)
            .unwrap()
            .compute(&input, penalty_scale)
            .unwrap()
    }

    fn raw(&self, term: RewardTerm) -> f64 {
        self.compute_with(&RewardConfig::default(), 1.0).raw(term)
    }
}

fn assert_close(what: &str, actual: f64, expected: f64) {
    assert!((actual - expected).abs() < 1e-9, "{what}: {actual} vs {expected}");
}

#[test]
fn a_robot_on_its_reference_gets_full_task_reward_and_no_penalty() {
    let scene = Scene::new();
    let b = scene.compute_with(&RewardConfig::default(), 1.0);
    for term in RewardTerm::ALL {
        let expected = match term {
            RewardTerm::TrackBodyPosition => 1.5,
            t if t.group() == RewardGroup::Task => 1.0,
            _ => 0.0,
        };
        assert_close(term.name(), b.raw(term), expected);
    }
}

#[test]
fn penalty_terms_match_hand_computed_values() {
    let mut s = Scene::new();
    let knee = s.model.joints[3].clone();
    assert_eq!(knee.effort, 300.0);
    s.torques[3] = 0.85 * 300.0 + 10.0;
    s.torques[4] = -(0.85 * s.model.joints[4].effort + 5.0);
    assert_close("torque limits", s.raw(RewardTerm::TorqueLimits), 15.0);

    let mut s = Scene::new();
    s.robot.q[0] = s.model.joints[0].upper + 0.1;
    s.robot.q[1] = s.model.joints[1].lower - 0.2;
    assert_close("dof position limits", s.raw(RewardTerm::DofPositionLimits), 0.3);

    let mut s = Scene::new();
    s.robot.qd[0] = 0.85 * s.model.joints[0].velocity + 0.5;
    s.robot.qd[1] = -(0.85 * s.model.joints[1].velocity + 3.0);
    assert_close(
        "dof velocity limits (excess clipped to 1)",
        s.raw(RewardTerm::DofVelocityLimits),
        1.5,
    );

    let mut s = Scene::new();
    s.terminated = true;
    assert_close("termination", s.raw(RewardTerm::Termination), 1.0);
}

#[test]
fn regularisation_terms_match_hand_computed_values() {
    let mut s = Scene::new();
    s.robot.qd[2] = 0.1;
    s.robot.qd[5] = 0.2;
    s.previous_qd[5] = 0.2;
    // (0.1 / 0.02)² = 25; joint 5 did not accelerate.
    assert_close("dof acceleration", s.raw(RewardTerm::DofAcceleration), 25.0);
    assert_close("dof velocity", s.raw(RewardTerm::DofVelocity), 0.05);

    let mut s = Scene::new();
    s.action[0] = 0.5;
    s.action[10] = 0.25; // torso: upper body
    s.previous_action[12] = 0.125;
    assert_close("lower action rate", s.raw(RewardTerm::LowerActionRate), 0.25);
    assert_close("upper action rate", s.raw(RewardTerm::UpperActionRate), 0.078125);

    let mut s = Scene::new();
    s.torques[0] = 3.0;
    s.torques[1] = 4.0;
    assert_close("torque", s.raw(RewardTerm::Torque), 25.0);

    let mut s = Scene::new();
    s.feet[0].rotation = quat_from_rpy(30f64.to_radians(), 0.0, 0.0);
    s.feet[1].rotation = quat_from_rpy(0.0, 30f64.to_radians(), 2.0);
    assert_close("feet orientation", s.raw(RewardTerm::FeetOrientation), 1.0);

    let mut s = Scene::new();
    s.events[0].first_contact = true;
    s.events[0].last_air_time = 0.45;
    s.events[0].max_height_in_air = 0.1;
    s.events[1].first_contact = true;
    s.events[1].last_air_time = 0.25;
    s.events[1].max_height_in_air = 0.3;
    assert_close("max feet height", s.raw(RewardTerm::MaxFeetHeight), 0.15);
    assert_close("air time, reference standing", s.raw(RewardTerm::FeetAirTime), 0.0);
    s.reference.root_twist.linear = DVec3::new(0.5, 0.0, 0.0);
    assert_close("air time, reference walking", s.raw(RewardTerm::FeetAirTime), 0.2);

    let mut s = Scene::new();
    s.feet[0].contact_force = DVec3::new(0.0, 0.0, 600.0);
    assert_close("feet contact force", s.raw(RewardTerm::FeetContactForce), 100.0);
    assert_close("no stumble", s.raw(RewardTerm::Stumble), 0.0);
    s.feet[1].contact_force = DVec3::new(10.0, 0.0, 1.0);
    assert_close("stumble", s.raw(RewardTerm::Stumble), 1.0);

    let mut s = Scene::new();
    s.feet[0].linear_velocity = DVec3::new(0.3, 0.4, 0.0);
    s.feet[1].linear_velocity = DVec3::new(1.0, 0.0, 0.0);
    s.events[1].in_contact = false;
    assert_close("slippage counts feet in contact", s.raw(RewardTerm::Slippage), 0.5);
    assert_close("one foot down", s.raw(RewardTerm::InTheAir), 0.0);
    s.events[0].in_contact = false;
    assert_close("in the air", s.raw(RewardTerm::InTheAir), 1.0);

    let mut s = Scene::new();
    s.robot.root.rotation = quat_from_rpy(30f64.to_radians(), 0.0, 0.0);
    assert_close("orientation", s.raw(RewardTerm::Orientation), 0.25);
}

#[test]
fn task_terms_match_hand_computed_values() {
    let mut s = Scene::new();
    s.robot.q[0] += 0.5;
    s.robot.qd[0] = 1.0;
    assert_close(
        "dof position",
        s.raw(RewardTerm::TrackDofPosition),
        (-(0.25 / 19.0) / 0.5f64).exp(),
    );
    assert_close(
        "dof velocity",
        s.raw(RewardTerm::TrackDofVelocity),
        (-1.0f64 / 19.0).exp(),
    );

    let mut s = Scene::new();
    s.keypoints.positions[0] += DVec3::new(0.3, 0.0, 0.0); // pelvis: lower half
    let head = s.model.keypoint_index("head_keypoint").unwrap();
    s.keypoints.positions[head] += DVec3::new(0.0, 0.0, 0.1); // upper half and VR point
    let lower = 0.5 * (-(0.09 / 33.0) / 0.5f64).exp();
    let upper = (-(0.01 / 36.0) / 0.03f64).exp();
    assert_close("body position", s.raw(RewardTerm::TrackBodyPosition), lower + upper);
    assert_close(
        "vr keypoints",
        s.raw(RewardTerm::TrackVrKeypoints),
        (-(0.01 / 9.0) / 0.03f64).exp(),
    );

    let mut s = Scene::new();
    s.keypoints.rotations[5] = DQuat::from_rotation_z(0.3) * s.keypoints.rotations[5];
    s.keypoints.linear_velocities[2] = DVec3::X;
    s.keypoints.angular_velocities[7] = DVec3::new(0.0, 2.0, 0.0);
    assert_close(
        "body rotation",
        s.raw(RewardTerm::TrackBodyRotation),
        (-(0.09 / 23.0) / 0.1f64).exp(),
    );
    assert_close(
        "body velocity",
        s.raw(RewardTerm::TrackBodyVelocity),
        (-(1.0 / 69.0) / 10.0f64).exp(),
    );
    assert_close(
        "body angular velocity",
        s.raw(RewardTerm::TrackBodyAngularVelocity),
        (-(4.0 / 69.0) / 10.0f64).exp(),
    );

    let mut s = Scene::new();
    s.robot.root_twist.linear = DVec3::new(0.3, 0.4, 0.0);
    s.robot.root.rotation = DQuat::from_rotation_x(0.2);
    assert_close("root velocity", s.raw(RewardTerm::TrackRootVelocity), (-0.25f64).exp());
    assert_close(
        "root rotation",
        s.raw(RewardTerm::TrackRootRotation),
        (-0.04 / 0.1f64).exp(),
    );
}

#[test]
fn total_is_the_weighted_sum_with_penalties_scaled() {
    let mut s = Scene::new();
    s.torques[0] = 3.0;
    s.terminated = true;
    s.robot.q[0] += 0.5;
    let config = RewardConfig::default();
    let b = s.compute_with(&config, 0.5);
    let mut expected = 0.0;
    for term in RewardTerm::ALL {
        let scale = if term.group() == RewardGroup::Task { 1.0 } else { 0.5 };
        let w = config.weights.get(term) * b.raw(term) * scale;
        assert_close(term.name(), b.weighted(term), w);
        expected += w;
    }
    assert_close("total", b.total, expected);
    assert_close("termination weight", b.weighted(RewardTerm::Termination), -125.0);
    let named: Vec<_> = b.named().collect();
    assert_eq!(named.len(), NUM_REWARD_TERMS);
    assert_eq!(named[3].0, "termination");

    let by_dt = RewardConfig {
        scale_by_dt: true,
        ..RewardConfig::default()
    };
    assert_close("scaled by dt", s.compute_with(&by_dt, 0.5).total, expected * DT);
}

#[test]
fn feet_tracker_reports_air_time_and_lift_at_touchdown() {
    let mut tracker = FeetTracker::new(1);
    let mut events = [FootEvent::default()];
    let foot = |force: f64, height: f64| FootState {
        contact_force: DVec3::new(0.0, 0.0, force),
        linear_velocity: DVec3::ZERO,
        rotation: DQuat::IDENTITY,
        height,
    };
    tracker.update(&[foot(300.0, 0.05)], 1.0, DT, &mut events);
    assert!(events[0].in_contact && !events[0].first_contact);
    for i in 0..10 {
        tracker.update(&[foot(0.0, 0.05 + 0.02 * i as f64)], 1.0, DT, &mut events);
        assert!(!events[0].in_contact);
    }
    tracker.update(&[foot(300.0, 0.05)], 1.0, DT, &mut events);
    assert!(events[0].first_contact);
    assert_close("air time (touchdown step included)", events[0].last_air_time, 11.0 * DT);
    assert_close("max height", events[0].max_height_in_air, 0.23);
    tracker.update(&[foot(300.0, 0.05)], 1.0, DT, &mut events);
    assert!(!events[0].first_contact && events[0].last_air_time == 0.0);
}

#[test]
fn penalty_curriculum_follows_episode_length() {
    let config = PenaltyCurriculumConfig {
        initial_scale: 0.5,
        degree: 0.1,
        averaging_window: 10.0,
        ..PenaltyCurriculumConfig::default()
    };
    let mut c = PenaltyCurriculum::new(&config).unwrap();
    assert_eq!(c.scale(), 0.5);
    // Two episodes of 20 steps: average 0 · 0.8 + 20 · 0.2 = 4, below 50: scale down by 10 %.
    c.on_episodes_ended(&[20, 20]);
    assert_close("average", c.average_episode_length(), 4.0);
    assert_close("scale down", c.scale(), 0.45);
    // A full window of long episodes: average 1000, above 125: scale up.
    c.on_episodes_ended(&[1000; 10]);
    assert_close("average", c.average_episode_length(), 1000.0);
    assert_close("scale up", c.scale(), 0.495);
    for _ in 0..100 {
        c.on_episodes_ended(&[1000; 10]);
    }
    assert_eq!(c.scale(), 1.0, "clamped at max_scale");
    // Between the thresholds the scale holds.
    c.restore(0.7, 100.0);
    c.on_episodes_ended(&[100; 10]);
    assert_close("hold", c.scale(), 0.7);

    let off = PenaltyCurriculumConfig {
        enabled: false,
        initial_scale: 0.5,
        ..config
    };
    let mut c = PenaltyCurriculum::new(&off).unwrap();
    c.on_episodes_ended(&[1; 10]);
    assert_eq!(c.scale(), 1.0);
}

#[test]
fn reward_config_parses_with_defaults_and_rejects_bad_values() {
    let config: RewardConfig = toml::from_str("[weights]\ntrack_root_velocity = 50.0\n").unwrap();
    assert_eq!(config.weights.track_root_velocity, 50.0);
    assert_eq!(config.weights.termination, -250.0);
    assert!(toml::from_str::<RewardConfig>("[weights]\nroot_velocity = 1.0\n").is_err());
    let text = toml::to_string(&RewardConfig::default()).unwrap();
    assert_eq!(toml::from_str::<RewardConfig>(&text).unwrap(), RewardConfig::default());

    let mut bad = RewardConfig::default();
    bad.sigmas.body_rotation = 0.0;
    let err = RewardFunction::new(&bad, &RobotModel::h1()).unwrap_err();
    assert!(err.to_string().contains("reward.sigmas.body_rotation"), "{err}");
    let mut bad = RewardConfig::default();
    bad.weights.torque = f64::NAN;
    assert!(bad
        .validate()
        .unwrap_err()
        .to_string()
        .contains("reward.weights.torque"));
    let mut bad = RewardConfig::default();
    bad.vr_keypoints.push("tail".into());
    let err = RewardFunction::new(&bad, &RobotModel::h1()).unwrap_err();
    assert!(err.to_string().contains("reward.vr_keypoints[3]"), "{err}");
    let mut bad = RewardConfig::default();
    bad.penalty_curriculum.min_scale = 2.0;
    assert!(bad.validate().is_err());
}

#[test]
fn reward_inputs_of_the_wrong_size_are_errors() {
    let s = Scene::new();
    let input = RewardInput {
        robot: &s.robot,
        previous_qd: &s.previous_qd,
        robot_keypoints: s.keypoints.view(),
        reference: &s.reference,
        torques: &s.torques[..18],
        action: &s.action,
        previous_action: &s.previous_action,
        feet: &s.feet,
        foot_events: &s.events,
        terminated: false,
        dt: DT,
    };
    let f = RewardFunction::new(&RewardConfig::default(), &s.model).unwrap();
    assert!(f.compute(&input, 1.0).unwrap_err().to_string().contains("torques"));
}

#[test]
fn a_non_finite_input_is_an_error_naming_the_input_or_term() {
    let mut s = Scene::new();
    s.torques[0] = f64::NAN;
    s.feet[1].contact_force.x = f64::NAN;
    let input = RewardInput {
        robot: &s.robot,
        previous_qd: &s.previous_qd,
        robot_keypoints: s.keypoints.view(),
        reference: &s.reference,
        torques: &s.torques,
        action: &s.action,
        previous_action: &s.previous_action,
        feet: &s.feet,
        foot_events: &s.events,
        terminated: false,
        dt: DT,
    };
    let f = RewardFunction::new(&RewardConfig::default(), &s.model).unwrap();
    let err = f.compute(&input, 1.0).unwrap_err();
    assert!(err.to_string().contains("torques[0]"), "{err}");
    let input = RewardInput {
        torques: &[0.0; 19],
        ..input
    };
    let err = f.compute(&input, 1.0).unwrap_err();
    assert!(err.to_string().contains("feet[1]"), "{err}");
    // Keypoint inputs are caught at the term they spoil.
    let mut keypoints = s.keypoints.clone();
    keypoints.angular_velocities[3].x = f64::NAN;
    let feet = Scene::new().feet;
    let input = RewardInput {
        feet: &feet,
        robot_keypoints: keypoints.view(),
        ..input
    };
    let err = f.compute(&input, 1.0).unwrap_err();
    assert!(
        err.to_string().contains("reward term track_body_angular_velocity"),
        "{err}"
    );
}
