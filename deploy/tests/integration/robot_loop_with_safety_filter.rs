//! The control loop's pieces together, on a first-order test double of the robot and a simulated clock:
//! a backend that stops measuring is damped within one stale threshold, and tracking resumes from where
//! the robot is once fresh states return; a policy spewing NaN never moves the robot outside its limits.

use crate::common::first_order_robot::FirstOrderRobot;
use hover_core::robot::RobotModel;
use hover_deploy::robot_interface::{JointCommand, RobotInterface};
use hover_deploy::safety::{DampingReason, SafetyConfig, SafetyFilter, SafetyInput, SafetyMode};

const DT: f64 = 0.02;

struct Loop {
    robot: FirstOrderRobot,
    filter: SafetyFilter,
}

impl Loop {
    fn new(model: &RobotModel) -> Loop {
        let config = SafetyConfig {
            recovery_ticks: 5,
            ..SafetyConfig::default()
        };
        Loop {
            robot: FirstOrderRobot::standing(model, 0.05),
            filter: SafetyFilter::new(model, config).unwrap(),
        }
    }

    /// One period: read, filter the policy's targets, write, let the robot move.
    fn tick(&mut self, policy: &[f64]) -> SafetyMode {
        let sample = self.robot.read_state().unwrap();
        let now = self.robot.clock;
        let command = self.filter.filter(&SafetyInput {
            now,
            state: &sample,
            command_timestamp: Some(now),
            policy_targets: policy,
        });
        self.robot.write_command(&command).unwrap();
        self.robot.advance(DT);
        self.filter.mode()
    }
}

#[test]
fn a_backend_that_stops_measuring_is_damped_and_recovers_with_hysteresis() {
    let model = RobotModel::h1();
    let mut control = Loop::new(&model);
    let knee = model.joint_index("left_knee").unwrap();
    let mut policy = model.default_q();
    policy[knee] += 0.3;
    for k in 1..=50 {
        let expected = if k < 5 {
            SafetyMode::Damping(DampingReason::Startup)
        } else {
            SafetyMode::Active
        };
        assert_eq!(control.tick(&policy), expected, "tick {k}");
    }
    let tracked = control.robot.state.q[knee];
    assert!(
        (tracked - policy[knee]).abs() < 1e-3,
        "the robot follows the target: {tracked}"
    );

    control.robot.measuring = false;
    // The last state ages by one period per tick; past max_state_age (0.05 s) the filter damps.
    let modes: Vec<SafetyMode> = (0..5).map(|_| control.tick(&policy)).collect();
    assert_eq!(
        modes[..2],
        [SafetyMode::Active; 2],
        "ages 0.02 and 0.04 s are fresh: {modes:?}"
    );
    assert_eq!(
        modes[2],
        SafetyMode::Damping(DampingReason::StaleState),
        "age 0.06 s is not"
    );
    assert!(control.robot.last_command().unwrap().is_damping());

    control.robot.measuring = true;
    let modes: Vec<SafetyMode> = (0..6).map(|_| control.tick(&policy)).collect();
    assert!(
        modes[..4].iter().all(|m| matches!(m, SafetyMode::Damping(_))),
        "{modes:?}"
    );
    assert_eq!(modes[4], SafetyMode::Active);
}

#[test]
fn a_policy_spewing_nan_and_huge_targets_never_drives_the_robot_out_of_its_limits() {
    let model = RobotModel::h1();
    let mut control = Loop::new(&model);
    let margin = control.filter.config().joint_limit_margin;
    let mut max_violation: f64 = f64::NEG_INFINITY;
    for k in 0..400 {
        let policy: Vec<f64> = if k % 7 == 3 {
            vec![f64::NAN; 19]
        } else {
            model
                .joints
                .iter()
                .enumerate()
                .map(|(i, j)| match (k / 20 + i) % 3 {
                    0 => j.upper + 5.0,
                    1 => j.lower - 5.0,
                    _ => 1e308,
                })
                .collect()
        };
        control.tick(&policy);
        if let Some(JointCommand::Position { targets, .. }) = control.robot.last_command() {
            for (t, j) in targets.iter().zip(&model.joints) {
                assert!(
                    t.is_finite() && *t >= j.lower + margin && *t <= j.upper - margin,
                    "{}: {t}",
                    j.name
                );
            }
        }
        for (q, j) in control.robot.state.q.iter().zip(&model.joints) {
            max_violation = max_violation.max(q - j.upper).max(j.lower - q);
        }
    }
    assert!(max_violation <= 0.0, "a joint left its limits by {max_violation}");
    let counters = control.filter.counters();
    assert_eq!(
        counters.damping_entries, 0,
        "single bad periods are held, not damped: {counters:?}"
    );
    assert!(
        counters.holding_ticks >= 50 && counters.rate_limited_elements > 0,
        "{counters:?}"
    );
}
