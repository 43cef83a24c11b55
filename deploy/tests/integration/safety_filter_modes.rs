//! The safety filter's modes: damping at startup and on stale data, hysteresis on recovery, holding the
//! last safe target on bad policy output, and clamping and rate limiting of good output.

use hover_core::robot::RobotModel;
use hover_core::state::RobotState;
use hover_deploy::robot_interface::{JointCommand, StateSample};
use hover_deploy::safety::{DampingReason, InvalidOutputResponse, SafetyConfig, SafetyFilter, SafetyInput, SafetyMode};

struct Rig {
    model: RobotModel,
    filter: SafetyFilter,
    now: f64,
}

impl Rig {
    fn new(config: SafetyConfig) -> Rig {
        let model = RobotModel::h1();
        let filter = SafetyFilter::new(&model, config).unwrap();
        Rig {
            model,
            filter,
            now: 0.0,
        }
    }

    /// One period with a fresh state at the default pose and a fresh command.
    fn fresh(&mut self, policy: &[f64]) -> JointCommand {
        self.tick(policy, 0.0, Some(0.0))
    }

    fn tick(&mut self, policy: &[f64], state_age: f64, command_age: Option<f64>) -> JointCommand {
        self.now += 0.02;
        let sample = StateSample {
            state: RobotState::default_standing(&self.model),
            timestamp: self.now - state_age,
        };
        self.filter.filter(&SafetyInput {
            now: self.now,
            state: &sample,
            command_timestamp: command_age.map(|a| self.now - a),
            policy_targets: policy,
        })
    }

    fn recover(&mut self) {
        let q = self.model.default_q();
        for _ in 0..self.filter.config().recovery_ticks {
            self.fresh(&q);
        }
        assert_eq!(self.filter.mode(), SafetyMode::Active);
    }
}

fn targets(command: &JointCommand) -> &[f64] {
    match command {
        JointCommand::Position { targets, .. } => targets,
        JointCommand::Damping { .. } => panic!("expected a position command, got damping"),
    }
}

fn config() -> SafetyConfig {
    SafetyConfig {
        recovery_ticks: 3,
        max_hold_ticks: 2,
        ..SafetyConfig::default()
    }
}

#[test]
fn starts_damping_and_tracks_after_the_recovery_ticks() {
    let mut rig = Rig::new(config());
    let q = rig.model.default_q();
    assert_eq!(rig.filter.mode(), SafetyMode::Damping(DampingReason::Startup));
    assert!(rig.fresh(&q).is_damping());
    assert!(rig.fresh(&q).is_damping());
    let command = rig.fresh(&q);
    assert_eq!(targets(&command), &q[..]);
    assert_eq!(rig.filter.mode(), SafetyMode::Active);
}

#[test]
fn a_stale_state_damps_at_once_and_recovery_needs_consecutive_fresh_periods() {
    let mut rig = Rig::new(config());
    rig.recover();
    let q = rig.model.default_q();
    assert!(rig.tick(&q, 0.2, Some(0.0)).is_damping());
    assert_eq!(rig.filter.mode(), SafetyMode::Damping(DampingReason::StaleState));
    // Two fresh periods, then a stale one: the count restarts.
    rig.fresh(&q);
    rig.fresh(&q);
    assert!(rig.tick(&q, 0.2, Some(0.0)).is_damping());
    assert!(rig.fresh(&q).is_damping());
    assert!(rig.fresh(&q).is_damping());
    assert!(!rig.fresh(&q).is_damping());
    assert_eq!(
        rig.filter.counters().damping_entries,
        1,
        "neither startup nor a fault while damping is an entry"
    );
}

#[test]
fn a_stale_or_missing_command_damps() {
    let mut rig = Rig::new(config());
    rig.recover();
    let q = rig.model.default_q();
    assert!(rig.tick(&q, 0.0, Some(5.0)).is_damping());
    assert_eq!(rig.filter.mode(), SafetyMode::Damping(DampingReason::StaleCommand));
    rig.recover();
    assert!(rig.tick(&q, 0.0, None).is_damping());
}

#[test]
fn a_state_from_the_future_or_with_nan_damps() {
    let mut rig = Rig::new(config());
    rig.recover();
    let q = rig.model.default_q();
    assert!(rig.tick(&q, -1.0, Some(0.0)).is_damping());
    rig.recover();
    assert!(rig.tick(&q, f64::NAN, Some(0.0)).is_damping());
    assert_eq!(rig.filter.mode(), SafetyMode::Damping(DampingReason::StaleState));
}

#[test]
fn non_finite_output_holds_the_last_safe_target_then_damps() {
    let mut rig = Rig::new(config());
    rig.recover();
    let mut q = rig.model.default_q();
    q[3] += 0.05;
    let safe = targets(&rig.fresh(&q)).to_vec();
    let mut bad = q.clone();
    bad[7] = f64::NAN;
    for _ in 0..2 {
        assert_eq!(targets(&rig.fresh(&bad)), &safe[..]);
        assert_eq!(rig.filter.mode(), SafetyMode::Holding);
    }
    assert!(rig.fresh(&bad).is_damping());
    assert_eq!(
        rig.filter.mode(),
        SafetyMode::Damping(DampingReason::InvalidPolicyOutput)
    );
    assert_eq!(rig.filter.counters().invalid_outputs, 3);
}

#[test]
fn a_wrong_sized_output_is_rejected_like_a_non_finite_one() {
    let mut rig = Rig::new(SafetyConfig {
        invalid_output: InvalidOutputResponse::Damp,
        ..config()
    });
    rig.recover();
    assert!(rig.fresh(&[0.0; 12]).is_damping());
}

#[test]
fn targets_are_clamped_inside_the_limits_less_the_margin() {
    let mut rig = Rig::new(SafetyConfig {
        rate_limit_factor: 1.0,
        ..config()
    });
    rig.recover();
    let far: Vec<f64> = rig.model.joints.iter().map(|j| j.upper + 10.0).collect();
    // The rate limit walks the targets there; they stop at the margin.
    let mut last = Vec::new();
    for _ in 0..200 {
        last = targets(&rig.fresh(&far)).to_vec();
    }
    for (t, j) in last.iter().zip(&rig.model.joints) {
        assert!((t - (j.upper - 0.02)).abs() < 1e-12, "{}: {t}", j.name);
    }
    assert!(rig.filter.counters().clamped_elements >= 19 * 200);
}

#[test]
fn a_jump_is_spread_over_periods_at_the_velocity_limit() {
    let mut rig = Rig::new(SafetyConfig {
        rate_limit_factor: 0.5,
        ..config()
    });
    rig.recover();
    let knee = rig.model.joint_index("left_knee").unwrap();
    let mut wanted = rig.model.default_q();
    wanted[knee] += 1.0;
    let step = rig.model.joints[knee].velocity * 0.02 * 0.5;
    let start = rig.model.default_q()[knee];
    for k in 1..=3 {
        let t = targets(&rig.fresh(&wanted))[knee];
        assert!((t - (start + k as f64 * step)).abs() < 1e-12, "period {k}: {t}");
    }
}

#[test]
fn after_damping_the_first_target_starts_from_the_measured_position() {
    let mut rig = Rig::new(config());
    rig.recover();
    let knee = rig.model.joint_index("left_knee").unwrap();
    let mut wanted = rig.model.default_q();
    wanted[knee] += 1.0;
    let step = rig.model.joints[knee].velocity * 0.02;
    rig.fresh(&wanted);
    rig.fresh(&wanted);
    // Damping forgets the targets; the robot (measured at the default pose) is where tracking resumes.
    rig.tick(&wanted, 1.0, Some(0.0));
    for _ in 0..2 {
        rig.fresh(&wanted);
    }
    let t = targets(&rig.fresh(&wanted))[knee];
    assert!((t - (rig.model.default_q()[knee] + step)).abs() < 1e-12, "{t}");
}

#[test]
fn damping_mode_has_zero_stiffness_and_scaled_damping() {
    let mut rig = Rig::new(SafetyConfig {
        damping_scale: 2.0,
        ..config()
    });
    let q = rig.model.default_q();
    match rig.fresh(&q) {
        JointCommand::Damping { damping } => {
            for (d, j) in damping.iter().zip(&rig.model.joints) {
                assert_eq!(*d, 2.0 * j.damping);
            }
        }
        other => panic!("expected damping, got {other:?}"),
    }
}
