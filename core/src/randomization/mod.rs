//! Domain randomisation: per-episode physical parameters drawn from a seeded RNG, recorded as a plain
//! struct that the environment applies and the critic observes.

mod config;
mod curriculum;

pub use config::{DelayConfig, DelayUnit, ObservationNoiseConfig, PushConfig, PushMode, RandomizationConfig, Ranged};
pub use curriculum::{RandomizationCurriculum, RandomizationCurriculumConfig};

use std::collections::BTreeMap;

use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::math::DVec3;
use crate::robot::RobotModel;
use crate::symmetric_noise;
use crate::validation::ValidationError;

/// One episode's draw. Identity values: scales 1, offsets 0, no delay, no noise, no pushes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EpisodeRandomization {
    /// Multiplier on the nominal ground friction.
    pub friction_scale: f64,
    /// Mass multiplier per body, in `RobotModel::bodies` order.
    pub mass_scales: Vec<f64>,
    /// The body whose centre of mass is offset, and the offset (body frame, metres).
    pub torso_body: usize,
    pub torso_com_offset: DVec3,
    /// Stiffness and damping multipliers per joint.
    pub kp_scales: Vec<f64>,
    pub kd_scales: Vec<f64>,
    /// Steps (of `control_delay_unit`) between a policy action and its first effect.
    pub control_delay_steps: u32,
    #[serde(default)]
    pub control_delay_unit: DelayUnit,
    /// Torque noise amplitude as a fraction of each joint's effort limit.
    pub torque_noise_scale: f64,
    /// Seconds between pushes; `None` when pushes are off.
    pub push_interval_s: Option<f64>,
    /// Largest horizontal velocity change per axis of a push (m/s).
    pub push_max_velocity: f64,
    /// Observation noise amplitudes by slice name (empty when off); resolve with [`crate::obs::ObsNoise`].
    pub observation_noise: BTreeMap<String, f64>,
}

impl EpisodeRandomization {
    /// The nominal robot.
    pub fn identity(model: &RobotModel) -> EpisodeRandomization {
        Self::identity_of(model.bodies.len(), model.num_joints())
    }

    fn identity_of(num_bodies: usize, num_joints: usize) -> EpisodeRandomization {
        EpisodeRandomization {
            friction_scale: 1.0,
            mass_scales: vec![1.0; num_bodies],
            torso_body: 0,
            torso_com_offset: DVec3::ZERO,
            kp_scales: vec![1.0; num_joints],
            kd_scales: vec![1.0; num_joints],
            control_delay_steps: 0,
            control_delay_unit: DelayUnit::default(),
            torque_noise_scale: 0.0,
            push_interval_s: None,
            push_max_velocity: 0.0,
            observation_noise: BTreeMap::new(),
        }
    }

    /// The control delay in physics steps, with `decimation` physics steps per policy step.
    pub fn control_delay_physics_steps(&self, decimation: u32) -> u32 {
        self.control_delay_unit
            .physics_steps(self.control_delay_steps, decimation)
    }

    /// A push's velocity change: `U(−max, max)` on x and y, none on z.
    pub fn sample_push<R: Rng + ?Sized>(&self, rng: &mut R) -> DVec3 {
        let m = self.push_max_velocity;
        if m <= 0.0 {
            return DVec3::ZERO;
        }
        DVec3::new(rng.random_range(-m..=m), rng.random_range(-m..=m), 0.0)
    }

    /// Torque noise for consecutive physics steps, `U(−1, 1) · scale · effort` per joint: `out` holds one
    /// joint vector after another, `efforts` one per joint. One batch for every step of a policy step
    /// draws the same values as a call per step.
    pub fn sample_torque_noise<R: Rng + ?Sized>(&self, efforts: &[f64], rng: &mut R, out: &mut [f64]) {
        if self.torque_noise_scale > 0.0 && !efforts.is_empty() {
            let mut joint = 0;
            symmetric_noise::for_each_f64(rng, out.len(), |i, u| {
                out[i] = u * self.torque_noise_scale * efforts[joint];
                joint = if joint + 1 == efforts.len() { 0 } else { joint + 1 };
            });
        } else {
            out.fill(0.0);
        }
    }
}

/// A randomisation config checked and resolved against a robot model.
#[derive(Clone, Debug)]
pub struct EpisodeRandomizer {
    config: RandomizationConfig,
    mass_bodies: Vec<usize>,
    torso_body: usize,
    num_bodies: usize,
    num_joints: usize,
}

impl EpisodeRandomizer {
    pub fn new(config: &RandomizationConfig, model: &RobotModel) -> Result<EpisodeRandomizer, ValidationError> {
        config.validate()?;
        let body = |name: &str, field: &str| {
            model
                .body_index(name)
                .ok_or_else(|| ValidationError::invalid(field, format!("'{name}' is not a body of {}", model.name)))
        };
        let mass_bodies = if config.mass_bodies.is_empty() {
            (0..model.bodies.len()).collect()
        } else {
            config
                .mass_bodies
                .iter()
                .enumerate()
                .map(|(i, n)| body(n, &format!("randomization.mass_bodies[{i}]")))
                .collect::<Result<_, _>>()?
        };
        Ok(EpisodeRandomizer {
            config: config.clone(),
            mass_bodies,
            torso_body: body(&config.torso_body, "randomization.torso_body")?,
            num_bodies: model.bodies.len(),
            num_joints: model.num_joints(),
        })
    }

    pub fn config(&self) -> &RandomizationConfig {
        &self.config
    }

    /// Draws one episode's parameters.
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> EpisodeRandomization {
        self.sample_scaled(rng, 1.0)
    }

    /// Draws one episode's parameters at `strength` ∈ [0, 1] of the configured ranges: each value is
    /// moved from its identity towards the full draw by that fraction (0: the nominal robot, 1:
    /// [`Self::sample`]). The generator advances by the same draws whatever the strength.
    pub fn sample_scaled<R: Rng + ?Sized>(&self, rng: &mut R, strength: f64) -> EpisodeRandomization {
        let mut episode = EpisodeRandomization::identity_of(self.num_bodies, self.num_joints);
        self.sample_scaled_into(rng, strength, &mut episode);
        episode
    }

    /// [`sample_scaled`](Self::sample_scaled) into an earlier draw, reusing its allocations (an
    /// environment draws one at every reset).
    pub fn sample_scaled_into<R: Rng + ?Sized>(&self, rng: &mut R, strength: f64, out: &mut EpisodeRandomization) {
        let c = &self.config;
        let s = strength.clamp(0.0, 1.0);
        let draw = |r: &Ranged, rng: &mut R, identity: f64| {
            if r.enabled {
                identity + s * (r.range.sample(rng) - identity)
            } else {
                identity
            }
        };
        out.friction_scale = draw(&c.friction, rng, 1.0);
        out.mass_scales.clear();
        out.mass_scales.resize(self.num_bodies, 1.0);
        for &b in &self.mass_bodies {
            out.mass_scales[b] = draw(&c.link_mass, rng, 1.0);
        }
        out.torso_body = self.torso_body;
        out.torso_com_offset = DVec3::new(
            draw(&c.torso_com, rng, 0.0),
            draw(&c.torso_com, rng, 0.0),
            draw(&c.torso_com, rng, 0.0),
        );
        for scales in [&mut out.kp_scales, &mut out.kd_scales] {
            scales.clear();
            scales.extend((0..self.num_joints).map(|_| draw(&c.pd_gains, rng, 1.0)));
        }
        out.control_delay_steps = if c.control_delay.enabled {
            let full = rng.random_range(c.control_delay.min_steps..=c.control_delay.max_steps);
            (s * f64::from(full)).round() as u32
        } else {
            0
        };
        out.control_delay_unit = c.control_delay.unit;
        let pushes = c.push.enabled && s > 0.0;
        out.torque_noise_scale = draw(&c.torque_noise, rng, 0.0);
        out.push_interval_s = pushes.then_some(c.push.interval_s);
        out.push_max_velocity = if pushes { s * c.push.max_velocity } else { 0.0 };
        let scales = &c.observation_noise.scales;
        let noise = &mut out.observation_noise;
        if !(c.observation_noise.enabled && s > 0.0) {
            noise.clear();
        } else if noise.keys().eq(scales.keys()) {
            // The same slices as the last draw: new amplitudes, no new names.
            for (amplitude, scale) in noise.values_mut().zip(scales.values()) {
                *amplitude = s * scale;
            }
        } else {
            *noise = scales.iter().map(|(k, v)| (k.clone(), s * v)).collect();
        }
    }
}

/// How many policy steps old the targets are that act at physics `substep` (0-based) of a policy step,
/// under a control delay of `delay_physics_steps` with `decimation` physics steps per policy step: 0 is
/// the targets of this step, 1 those of the step before, and so on.
pub fn delayed_targets_age(delay_physics_steps: u32, substep: u32, decimation: u32) -> u32 {
    if delay_physics_steps <= substep {
        0
    } else {
        (delay_physics_steps - substep).div_ceil(decimation.max(1))
    }
}

/// Checks `config` against `model` and draws one episode (convenience over [`EpisodeRandomizer`]).
pub fn sample_episode<R: Rng + ?Sized>(
    config: &RandomizationConfig,
    model: &RobotModel,
    rng: &mut R,
) -> Result<EpisodeRandomization, ValidationError> {
    Ok(EpisodeRandomizer::new(config, model)?.sample(rng))
}

#[cfg(test)]
mod tests;
