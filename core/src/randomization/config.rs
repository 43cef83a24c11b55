//! Domain randomisation settings (the OmniH2O/HOVER ranges by default), each part on/off and ranged.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::validation::{check_non_negative, check_positive, Interval, ValidationError};

/// One randomised quantity: when off, its identity value is used.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ranged {
    pub enabled: bool,
    pub range: Interval,
}

impl Ranged {
    const fn on(low: f64, high: f64) -> Ranged {
        Ranged {
            enabled: true,
            range: Interval::new(low, high),
        }
    }

    fn validate(&self, field: &str) -> Result<(), ValidationError> {
        self.range.validate(&format!("{field}.range"))
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RandomizationConfig {
    /// Ground friction as a multiple of the nominal.
    pub friction: Ranged,
    /// Link mass multiplier, drawn independently for each body of `mass_bodies`.
    pub link_mass: Ranged,
    /// Bodies whose mass is randomised (the official code's: pelvis, hips, torso). Empty means all.
    pub mass_bodies: Vec<String>,
    /// Offset of the torso's centre of mass, metres, drawn independently per axis.
    pub torso_com: Ranged,
    /// The body that `torso_com` moves.
    pub torso_body: String,
    /// PD gain multiplier, drawn independently for each joint's stiffness and damping.
    pub pd_gains: Ranged,
    /// Range of the episode's torque noise amplitude, as a fraction of each joint's effort limit: each
    /// physics step adds `U(−1, 1) · amplitude · effort` to the torque.
    pub torque_noise: Ranged,
    pub push: PushConfig,
    /// Control delay (integers, inclusive), in policy steps as the official code counts it (0–3: at most
    /// 60 ms at 50 Hz) or in physics steps.
    pub control_delay: DelayConfig,
    pub observation_noise: ObservationNoiseConfig,
}

/// Random pushes: every `interval_s`, the root's horizontal velocity is set to (or changed by)
/// `U(−max, max)` per axis, and the tracking-distance termination rests for `distance_grace_steps`
/// policy steps, since a push throws every keypoint off its reference.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PushConfig {
    pub enabled: bool,
    pub interval_s: f64,
    pub max_velocity: f64,
    #[serde(default)]
    pub mode: PushMode,
    #[serde(default = "official_push_grace_steps")]
    pub distance_grace_steps: u32,
}

fn official_push_grace_steps() -> u32 {
    60
}

/// What a push does to the root's horizontal velocity.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PushMode {
    /// Sets it (the official code, Isaac Lab's `push_by_setting_velocity`).
    #[default]
    Set,
    /// Adds to it.
    Add,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DelayConfig {
    pub enabled: bool,
    pub min_steps: u32,
    pub max_steps: u32,
    #[serde(default)]
    pub unit: DelayUnit,
}

/// What one step of control delay is.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DelayUnit {
    /// A policy step (the official code: its delay buffer holds actions).
    #[default]
    PolicySteps,
    /// A physics step (5 ms): the previous targets hold for that many physics steps of the next policy
    /// step, a delay of at most one policy step.
    PhysicsSteps,
}

impl DelayUnit {
    /// Physics steps in `steps` of this unit, with `decimation` physics steps per policy step.
    pub fn physics_steps(self, steps: u32, decimation: u32) -> u32 {
        match self {
            DelayUnit::PolicySteps => steps * decimation,
            DelayUnit::PhysicsSteps => steps,
        }
    }
}

/// Uniform noise amplitudes keyed by observation slice name (see [`crate::obs`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObservationNoiseConfig {
    pub enabled: bool,
    pub scales: BTreeMap<String, f64>,
}

impl Default for RandomizationConfig {
    fn default() -> Self {
        RandomizationConfig {
            friction: Ranged::on(0.7, 1.3),
            link_mass: Ranged::on(0.7, 1.3),
            mass_bodies: [
                "pelvis",
                "left_hip_yaw_link",
                "left_hip_roll_link",
                "left_hip_pitch_link",
                "right_hip_yaw_link",
                "right_hip_roll_link",
                "right_hip_pitch_link",
                "torso_link",
            ]
            .map(String::from)
            .to_vec(),
            torso_com: Ranged::on(-0.1, 0.1),
            torso_body: "torso_link".into(),
            pd_gains: Ranged::on(0.75, 1.25),
            torque_noise: Ranged::on(0.05, 0.15),
            push: PushConfig {
                enabled: true,
                interval_s: 5.0,
                max_velocity: 1.0,
                mode: PushMode::Set,
                distance_grace_steps: official_push_grace_steps(),
            },
            control_delay: DelayConfig {
                enabled: true,
                min_steps: 0,
                max_steps: 3,
                unit: DelayUnit::PolicySteps,
            },
            observation_noise: ObservationNoiseConfig {
                enabled: true,
                scales: [
                    ("joint_positions", 0.01),
                    ("joint_velocities", 0.15),
                    ("base_angular_velocity", 0.3),
                    ("projected_gravity", 0.05),
                ]
                .map(|(k, v)| (k.to_string(), v))
                .into_iter()
                .collect(),
            },
        }
    }
}

impl RandomizationConfig {
    /// No randomisation at all: every sample is the identity.
    pub fn off() -> RandomizationConfig {
        let mut c = RandomizationConfig::default();
        c.friction.enabled = false;
        c.link_mass.enabled = false;
        c.torso_com.enabled = false;
        c.pd_gains.enabled = false;
        c.torque_noise.enabled = false;
        c.push.enabled = false;
        c.control_delay.enabled = false;
        c.observation_noise.enabled = false;
        c
    }

    pub fn validate(&self) -> Result<(), ValidationError> {
        self.friction.validate("randomization.friction")?;
        self.link_mass.validate("randomization.link_mass")?;
        self.torso_com.validate("randomization.torso_com")?;
        self.pd_gains.validate("randomization.pd_gains")?;
        self.torque_noise.validate("randomization.torque_noise")?;
        for (field, r) in [
            ("randomization.friction.range", &self.friction.range),
            ("randomization.link_mass.range", &self.link_mass.range),
            ("randomization.pd_gains.range", &self.pd_gains.range),
            ("randomization.torque_noise.range", &self.torque_noise.range),
        ] {
            check_non_negative(field, r.low)?;
        }
        check_positive("randomization.push.interval_s", self.push.interval_s)?;
        check_non_negative("randomization.push.max_velocity", self.push.max_velocity)?;
        if self.control_delay.min_steps > self.control_delay.max_steps {
            return Err(ValidationError::invalid(
                "randomization.control_delay",
                format!(
                    "min_steps {} is above max_steps {}",
                    self.control_delay.min_steps, self.control_delay.max_steps
                ),
            ));
        }
        for (name, &s) in &self.observation_noise.scales {
            check_non_negative(&format!("randomization.observation_noise.scales.{name}"), s)?;
        }
        Ok(())
    }
}
