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
    /// Control delay in physics steps (integers, inclusive).
    pub control_delay: DelayConfig,
    pub observation_noise: ObservationNoiseConfig,
}

/// Random pushes: every `interval_s`, the root's horizontal velocity changes by `U(−max, max)` per axis.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PushConfig {
    pub enabled: bool,
    pub interval_s: f64,
    pub max_velocity: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DelayConfig {
    pub enabled: bool,
    pub min_steps: u32,
    pub max_steps: u32,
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
            torque_noise: Ranged::on(0.0, 0.1),
            push: PushConfig {
                enabled: true,
                interval_s: 5.0,
                max_velocity: 1.0,
            },
            control_delay: DelayConfig {
                enabled: true,
                min_steps: 0,
                max_steps: 3,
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
