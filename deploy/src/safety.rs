//! The safety filter between the policy and the robot.
//!
//! Every period the filter sees the policy's joint targets, the measured state and the age of the command,
//! and decides what reaches the motors. Its contract, held by property tests: whatever the input (NaN,
//! ±∞, huge values, wrong sizes, stale or non-finite timestamps), every position target it emits is finite,
//! inside the joint limits shrunk by a margin, and within the per-period rate limit of the previous target.
//!
//! Faults and responses:
//! - an invalid policy output (non-finite or wrong size) holds the last safe target for a few periods,
//!   then (or at once, if so configured) switches to damping;
//! - a stale or invalid state, or a stale command, switches to damping at once;
//! - damping is left only after `recovery_ticks` consecutive fault-free periods (hysteresis), and the first
//!   target after it starts from the measured joint positions, not from where the robot was before.

use hover_core::robot::RobotModel;
use serde::{Deserialize, Serialize};

use crate::robot_interface::{JointCommand, StateSample};

/// Errors of a safety configuration.
#[derive(Debug, thiserror::Error)]
pub enum SafetyConfigError {
    #[error("{file}: {message}")]
    Parse { file: String, message: String },
    #[error("safety.{field}: {message}")]
    Invalid { field: &'static str, message: String },
    #[error("robot model, joint '{joint}': {message}")]
    Model { joint: String, message: String },
}

/// What the filter does with a policy output it cannot use.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InvalidOutputResponse {
    /// Keep the last safe target for up to `max_hold_ticks` periods, then damp.
    HoldLastSafe,
    /// Damp at once.
    Damp,
}

/// Thresholds of the safety filter. Every field has a default; a TOML table may set any subset.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SafetyConfig {
    /// Control period (s); the rate limit is per period.
    pub period: f64,
    /// Targets stay this far (rad) inside each joint's limits.
    pub joint_limit_margin: f64,
    /// The largest target change per period is `rate_limit_factor · velocity limit · period`.
    pub rate_limit_factor: f64,
    /// A state measured longer ago than this (s) is stale.
    pub max_state_age: f64,
    /// A command last updated longer ago than this (s) is stale.
    pub max_command_age: f64,
    /// Consecutive fault-free periods needed to leave damping.
    pub recovery_ticks: u32,
    pub invalid_output: InvalidOutputResponse,
    /// With `hold_last_safe`, the most consecutive periods a target is held before damping.
    pub max_hold_ticks: u32,
    /// Damping mode uses the model's joint damping times this factor.
    pub damping_scale: f64,
}

impl Default for SafetyConfig {
    fn default() -> Self {
        SafetyConfig {
            period: 0.02,
            joint_limit_margin: 0.02,
            rate_limit_factor: 1.0,
            max_state_age: 0.05,
            max_command_age: 0.5,
            recovery_ticks: 25,
            invalid_output: InvalidOutputResponse::HoldLastSafe,
            max_hold_ticks: 5,
            damping_scale: 1.0,
        }
    }
}

impl SafetyConfig {
    /// Parses a TOML table of safety settings; `file` names the source in errors.
    pub fn from_toml_str(text: &str, file: &str) -> Result<SafetyConfig, SafetyConfigError> {
        toml::from_str(text).map_err(|e| SafetyConfigError::Parse {
            file: file.to_string(),
            message: e.to_string(),
        })
    }

    /// Checks the thresholds on their own and against the robot's joints.
    pub fn validate(&self, model: &RobotModel) -> Result<(), SafetyConfigError> {
        let invalid = |field, message: String| Err(SafetyConfigError::Invalid { field, message });
        let positive = [
            ("period", self.period),
            ("max_state_age", self.max_state_age),
            ("max_command_age", self.max_command_age),
        ];
        for (field, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return invalid(field, format!("must be a positive number of seconds, got {value}"));
            }
        }
        if !(self.rate_limit_factor.is_finite() && self.rate_limit_factor > 0.0 && self.rate_limit_factor <= 1.0) {
            return invalid(
                "rate_limit_factor",
                format!("must be in (0, 1], got {}", self.rate_limit_factor),
            );
        }
        if !(self.damping_scale.is_finite() && self.damping_scale >= 0.0) {
            return invalid(
                "damping_scale",
                format!("must be a finite number ≥ 0, got {}", self.damping_scale),
            );
        }
        if self.recovery_ticks == 0 {
            return invalid("recovery_ticks", "must be at least 1".into());
        }
        if !(self.joint_limit_margin.is_finite() && self.joint_limit_margin >= 0.0) {
            return invalid(
                "joint_limit_margin",
                format!("must be a finite number ≥ 0, got {}", self.joint_limit_margin),
            );
        }
        for joint in &model.joints {
            let model_error = |message: String| {
                Err(SafetyConfigError::Model {
                    joint: joint.name.clone(),
                    message,
                })
            };
            if !(joint.lower.is_finite() && joint.upper.is_finite() && joint.lower < joint.upper) {
                return model_error(format!("unusable limits [{}, {}]", joint.lower, joint.upper));
            }
            if 2.0 * self.joint_limit_margin >= joint.upper - joint.lower {
                return invalid(
                    "joint_limit_margin",
                    format!(
                        "{} leaves no range for joint '{}' with limits [{}, {}]",
                        self.joint_limit_margin, joint.name, joint.lower, joint.upper
                    ),
                );
            }
            if ![joint.stiffness, joint.damping]
                .iter()
                .all(|g| g.is_finite() && *g >= 0.0)
            {
                return model_error(format!(
                    "unusable PD gains (stiffness {}, damping {})",
                    joint.stiffness, joint.damping
                ));
            }
            if !(joint.velocity.is_finite() && joint.velocity > 0.0) {
                return model_error(format!("no velocity limit to rate-limit with ({})", joint.velocity));
            }
        }
        Ok(())
    }
}

/// Why the filter is damping.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum DampingReason {
    /// No fault-free period has been seen yet.
    Startup,
    /// The state is older than `max_state_age`, or its timestamp is not finite.
    StaleState,
    /// The state has the wrong size or non-finite values.
    InvalidState,
    /// The command is older than `max_command_age`, or none was ever received.
    StaleCommand,
    /// The policy output was unusable for longer than the hold allows.
    InvalidPolicyOutput,
}

/// The filter's mode after a period.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SafetyMode {
    /// Policy targets pass, clamped and rate-limited.
    Active,
    /// The policy output was unusable; the last safe target is held.
    Holding,
    /// Zero stiffness, damping only.
    Damping(DampingReason),
}

/// What the filter saw in one period.
#[derive(Clone, Copy, Debug)]
pub struct SafetyInput<'a> {
    /// Seconds on the loop's monotonic clock.
    pub now: f64,
    pub state: &'a StateSample,
    /// When the command was last updated (the newest update among the unmasked elements, as
    /// `MaskedCommand::newest_update` gives it); `None` if never.
    pub command_timestamp: Option<f64>,
    /// The policy's joint position targets, in `RobotModel::joints` order.
    pub policy_targets: &'a [f64],
}

/// Counts of what the filter did, since it was built.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize)]
pub struct SafetyCounters {
    pub ticks: u64,
    pub active_ticks: u64,
    pub holding_ticks: u64,
    pub damping_ticks: u64,
    /// Times the filter entered damping.
    pub damping_entries: u64,
    /// Policy outputs rejected as non-finite or of the wrong size.
    pub invalid_outputs: u64,
    /// Target elements moved into the joint limits.
    pub clamped_elements: u64,
    /// Target elements shortened by the rate limit.
    pub rate_limited_elements: u64,
}

/// The safety filter for one robot. Position commands carry the model's PD gains.
#[derive(Clone, Debug)]
pub struct SafetyFilter {
    config: SafetyConfig,
    lower: Vec<f64>,
    upper: Vec<f64>,
    max_step: Vec<f64>,
    stiffness: Vec<f64>,
    damping: Vec<f64>,
    damping_mode_damping: Vec<f64>,
    mode: SafetyMode,
    /// The last position target sent; `None` after damping, so that the next one starts from the robot.
    last_target: Option<Vec<f64>>,
    fault_free_streak: u32,
    held_ticks: u32,
    counters: SafetyCounters,
}

/// A fault seen in one period, most severe first.
enum Fault {
    Damp(DampingReason),
    InvalidOutput,
}

impl SafetyFilter {
    /// A filter for `model`'s joints, starting in damping until `recovery_ticks` fault-free periods.
    pub fn new(model: &RobotModel, config: SafetyConfig) -> Result<SafetyFilter, SafetyConfigError> {
        config.validate(model)?;
        let margin = config.joint_limit_margin;
        Ok(SafetyFilter {
            lower: model.joints.iter().map(|j| j.lower + margin).collect(),
            upper: model.joints.iter().map(|j| j.upper - margin).collect(),
            max_step: model
                .joints
                .iter()
                .map(|j| j.velocity * config.period * config.rate_limit_factor)
                .collect(),
            stiffness: model.joints.iter().map(|j| j.stiffness).collect(),
            damping: model.joints.iter().map(|j| j.damping).collect(),
            damping_mode_damping: model.joints.iter().map(|j| j.damping * config.damping_scale).collect(),
            mode: SafetyMode::Damping(DampingReason::Startup),
            last_target: None,
            fault_free_streak: 0,
            held_ticks: 0,
            counters: SafetyCounters::default(),
            config,
        })
    }

    pub fn config(&self) -> &SafetyConfig {
        &self.config
    }

    pub fn mode(&self) -> SafetyMode {
        self.mode
    }

    pub fn counters(&self) -> &SafetyCounters {
        &self.counters
    }

    /// Lowest target per joint: the joint's lower limit plus the margin.
    pub fn lower_limits(&self) -> &[f64] {
        &self.lower
    }

    /// Highest target per joint: the joint's upper limit minus the margin.
    pub fn upper_limits(&self) -> &[f64] {
        &self.upper
    }

    /// The largest target change per period, per joint.
    pub fn max_steps(&self) -> &[f64] {
        &self.max_step
    }

    /// Decides what the robot gets this period.
    pub fn filter(&mut self, input: &SafetyInput) -> JointCommand {
        self.counters.ticks += 1;
        let fault = self.fault(input);
        let command = match (fault, self.mode) {
            (Some(Fault::Damp(reason)), _) => self.damp(reason),
            (Some(Fault::InvalidOutput), SafetyMode::Damping(_)) => self.damp(DampingReason::InvalidPolicyOutput),
            (Some(Fault::InvalidOutput), _) => self.hold_or_damp(),
            (None, SafetyMode::Damping(_)) => {
                self.fault_free_streak += 1;
                if self.fault_free_streak >= self.config.recovery_ticks {
                    self.track(input)
                } else {
                    self.damping_command()
                }
            }
            (None, _) => self.track(input),
        };
        match self.mode {
            SafetyMode::Active => self.counters.active_ticks += 1,
            SafetyMode::Holding => self.counters.holding_ticks += 1,
            SafetyMode::Damping(_) => self.counters.damping_ticks += 1,
        }
        command
    }

    fn fault(&mut self, input: &SafetyInput) -> Option<Fault> {
        let n = self.lower.len();
        let state = &input.state.state;
        if !is_fresh(input.now, input.state.timestamp, self.config.max_state_age) {
            return Some(Fault::Damp(DampingReason::StaleState));
        }
        if state.q.len() != n || state.qd.len() != n || !state.is_finite() {
            return Some(Fault::Damp(DampingReason::InvalidState));
        }
        let command_fresh = input
            .command_timestamp
            .is_some_and(|t| is_fresh(input.now, t, self.config.max_command_age));
        if !command_fresh {
            return Some(Fault::Damp(DampingReason::StaleCommand));
        }
        if input.policy_targets.len() != n || !input.policy_targets.iter().all(|v| v.is_finite()) {
            self.counters.invalid_outputs += 1;
            return Some(Fault::InvalidOutput);
        }
        None
    }

    /// A fault: damping starts, or goes on with the recovery count restarted.
    fn damp(&mut self, reason: DampingReason) -> JointCommand {
        if !matches!(self.mode, SafetyMode::Damping(_)) {
            self.counters.damping_entries += 1;
        }
        self.mode = SafetyMode::Damping(reason);
        self.fault_free_streak = 0;
        self.last_target = None;
        self.held_ticks = 0;
        self.damping_command()
    }

    fn damping_command(&self) -> JointCommand {
        JointCommand::Damping {
            damping: self.damping_mode_damping.clone(),
        }
    }

    fn hold_or_damp(&mut self) -> JointCommand {
        let can_hold = self.config.invalid_output == InvalidOutputResponse::HoldLastSafe
            && self.held_ticks < self.config.max_hold_ticks;
        match (&self.last_target, can_hold) {
            (Some(target), true) => {
                self.held_ticks += 1;
                self.mode = SafetyMode::Holding;
                self.position(target.clone())
            }
            _ => self.damp(DampingReason::InvalidPolicyOutput),
        }
    }

    /// Clamps the policy targets into the limits and rate-limits them from the last target, or from the
    /// measured positions when there is none.
    fn track(&mut self, input: &SafetyInput) -> JointCommand {
        let measured = &input.state.state.q;
        let mut target = Vec::with_capacity(self.lower.len());
        for i in 0..self.lower.len() {
            let (lo, hi) = (self.lower[i], self.upper[i]);
            let base = match &self.last_target {
                Some(last) => last[i],
                None => measured[i].clamp(lo, hi),
            };
            let wanted = input.policy_targets[i];
            let limited = wanted.clamp(lo, hi);
            if limited != wanted {
                self.counters.clamped_elements += 1;
            }
            let step = limited - base;
            let max_step = self.max_step[i];
            if step.abs() > max_step {
                self.counters.rate_limited_elements += 1;
            }
            // Both ends lie in [lo, hi]; the final clamp only removes rounding.
            target.push((base + step.clamp(-max_step, max_step)).clamp(lo, hi));
        }
        self.mode = SafetyMode::Active;
        self.held_ticks = 0;
        self.last_target = Some(target.clone());
        self.position(target)
    }

    fn position(&self, targets: Vec<f64>) -> JointCommand {
        JointCommand::Position {
            targets,
            stiffness: self.stiffness.clone(),
            damping: self.damping.clone(),
        }
    }
}

/// True when `timestamp` is finite and within `max_age` of `now`, either way: a timestamp far in the
/// future means the clocks disagree, which is no better than old data.
fn is_fresh(now: f64, timestamp: f64, max_age: f64) -> bool {
    let age = now - timestamp;
    age.is_finite() && age.abs() <= max_age
}
