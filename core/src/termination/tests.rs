use crate::command::CommandMask;
use crate::math::{quat_from_rpy, DQuat, DVec3};
use crate::obs::KeypointStates;
use crate::robot::RobotModel;
use crate::state::RobotState;

use super::*;

struct Scene {
    model: RobotModel,
    root_rotation: DQuat,
    forces: Vec<DVec3>,
    robot: Vec<DVec3>,
    reference: Vec<DVec3>,
    tracked: CommandMask,
    time: f64,
    motion_ended: bool,
}

impl Scene {
    fn new() -> Scene {
        let model = RobotModel::h1();
        let keypoints = KeypointStates::from_state(&model, &RobotState::default_standing(&model)).positions;
        let mut forces = vec![DVec3::ZERO; model.bodies.len()];
        for &f in &model.feet {
            forces[f] = DVec3::new(0.0, 0.0, 400.0);
        }
        Scene {
            forces,
            robot: keypoints.clone(),
            reference: keypoints,
            tracked: CommandMask::all(49),
            root_rotation: DQuat::IDENTITY,
            time: 1.0,
            motion_ended: false,
            model,
        }
    }

    fn check_with(&self, config: &TerminationConfig) -> EpisodeEnd {
        let input = TerminationInput {
            root_rotation: self.root_rotation,
            body_contact_forces: &self.forces,
            robot_keypoints: &self.robot,
            reference_keypoints: &self.reference,
            tracked: &self.tracked,
            episode_time_s: self.time,
            motion_ended: self.motion_ended,
            check_distance: true,
        };
        TerminationCheck::new(config, &self.model)
            .unwrap()
            .check(&input)
            .unwrap()
    }

    fn check(&self) -> EpisodeEnd {
        self.check_with(&TerminationConfig::default())
    }
}

#[test]
fn standing_on_the_reference_goes_on() {
    let end = Scene::new().check();
    assert_eq!(end, EpisodeEnd::default());
    assert!(!end.done());
}

#[test]
fn tilt_beyond_the_gravity_threshold_terminates() {
    let mut s = Scene::new();
    // Roll 40°: |g_y| = sin 40° ≈ 0.643 < 0.7. Roll 45°: ≈ 0.707 > 0.7.
    s.root_rotation = quat_from_rpy(40f64.to_radians(), 0.0, 2.0);
    assert!(!s.check().tilt);
    s.root_rotation = quat_from_rpy(45f64.to_radians(), 0.0, 2.0);
    assert!(s.check().tilt && s.check().terminated() && s.check().failed());
    s.root_rotation = quat_from_rpy(0.0, -45f64.to_radians(), 0.0);
    assert!(s.check().tilt);
}

#[test]
fn contact_on_a_body_other_than_a_foot_terminates() {
    let mut s = Scene::new();
    let knee = s.model.body_index("left_knee_link").unwrap();
    s.forces[knee] = DVec3::new(0.0, 0.5, 0.5);
    assert!(!s.check().undesired_contact, "below 1 N");
    s.forces[knee] = DVec3::new(0.0, 0.0, 5.0);
    assert!(s.check().undesired_contact);
}

#[test]
fn a_tracked_keypoint_too_far_from_its_reference_terminates() {
    let mut s = Scene::new();
    let hand = s.model.keypoint_index("left_hand_keypoint").unwrap();
    s.robot[hand] += DVec3::new(0.0, 0.4, 0.0);
    assert!(!s.check().too_far, "0.4 m");
    s.robot[hand] += DVec3::new(0.0, 0.2, 0.0);
    assert!(s.check().too_far, "0.6 m");
    s.tracked.set(hand, false);
    assert!(!s.check().too_far, "an untracked keypoint does not count");

    let mean = TerminationConfig {
        distance_rule: DistanceRule::MeanKeypoint,
        ..TerminationConfig::default()
    };
    s.tracked = CommandMask::all(49);
    assert!(!s.check_with(&mean).too_far, "mean 0.6 / 23");
    for p in &mut s.robot {
        *p += DVec3::new(0.6, 0.0, 0.0);
    }
    assert!(s.check_with(&mean).too_far);
}

#[test]
fn motion_end_terminates_without_failing_and_the_time_limit_truncates() {
    let mut s = Scene::new();
    s.motion_ended = true;
    let end = s.check();
    assert!(end.terminated() && !end.failed() && !end.truncated());

    let mut s = Scene::new();
    s.time = 19.98;
    assert!(!s.check().done());
    s.time = 20.0;
    let end = s.check();
    assert!(end.timeout && end.truncated() && !end.terminated() && end.done());
}

#[test]
fn motion_end_as_truncation_ends_the_episode_without_terminating_it() {
    let mut s = Scene::new();
    s.motion_ended = true;
    let truncating = TerminationConfig {
        motion_end: MotionEnd::Truncation,
        ..TerminationConfig::default()
    };
    let end = s.check_with(&truncating);
    assert!(end.done() && end.truncated() && !end.terminated() && !end.failed());

    // A failure at the clip's last step still terminates.
    s.root_rotation = quat_from_rpy(60f64.to_radians(), 0.0, 0.0);
    let end = s.check_with(&truncating);
    assert!(end.terminated() && end.failed() && !end.truncated());
}

#[test]
fn termination_config_is_validated_and_inputs_checked() {
    let bad = TerminationConfig {
        max_keypoint_distance: -1.0,
        ..TerminationConfig::default()
    };
    let err = TerminationCheck::new(&bad, &RobotModel::h1()).unwrap_err();
    assert!(err.to_string().contains("termination.max_keypoint_distance"), "{err}");
    assert!(toml::from_str::<TerminationConfig>("episode_length_s = 10.0\ntilt = 1.0").is_err());
    let parsed: TerminationConfig = toml::from_str("distance_rule = \"mean_keypoint\"").unwrap();
    assert_eq!(parsed.distance_rule, DistanceRule::MeanKeypoint);

    let s = Scene::new();
    let input = TerminationInput {
        root_rotation: s.root_rotation,
        body_contact_forces: &s.forces[1..],
        robot_keypoints: &s.robot,
        reference_keypoints: &s.reference,
        tracked: &s.tracked,
        episode_time_s: 0.0,
        motion_ended: false,
        check_distance: true,
    };
    let check = TerminationCheck::new(&TerminationConfig::default(), &s.model).unwrap();
    assert!(check
        .check(&input)
        .unwrap_err()
        .to_string()
        .contains("body_contact_forces"));
}

#[test]
fn non_finite_inputs_are_errors() {
    let mut s = Scene::new();
    s.robot[4].z = f64::NAN;
    let input = TerminationInput {
        root_rotation: s.root_rotation,
        body_contact_forces: &s.forces,
        robot_keypoints: &s.robot,
        reference_keypoints: &s.reference,
        tracked: &s.tracked,
        episode_time_s: 0.0,
        motion_ended: false,
        check_distance: true,
    };
    let check = TerminationCheck::new(&TerminationConfig::default(), &s.model).unwrap();
    assert!(check
        .check(&input)
        .unwrap_err()
        .to_string()
        .contains("robot_keypoints[4]"));
}
