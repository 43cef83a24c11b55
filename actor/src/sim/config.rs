//! Simulator settings shared by every environment ([`SimConfig`]) and the physical parameters drawn per
//! environment at reset for domain randomisation ([`PhysicsParams`]).

use hover_core::math::DVec3;
use hover_core::robot::RobotModel;
use serde::{Deserialize, Serialize};

use super::SimError;

/// How the PD law of the joints is integrated.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Actuator {
    /// Rapier's implicit joint spring and damper (`MultibodyJoint::set_spring`, the multibody's per-DoF
    /// damping): the backward-Euler PD `τ = kp·(q* − q⁺) − kd·q̇⁺` solved exactly in the joint-space
    /// dynamics, with no constraint row, as MuJoCo's implicitfast position actuator. A joint whose PD
    /// torque could reach its effort in the coming step is driven by the capped motor row of
    /// [`Actuator::ImplicitMotor`] instead, and a step in which a spring still came out above its effort
    /// (an impact) is taken again with that joint on its motor row: the applied torque never exceeds
    /// the effort. The default.
    #[default]
    ImplicitSpring,
    /// Rapier's `MotorModel::ForceBased` joint motor on every joint: the same PD law as a soft constraint
    /// row of the velocity solver, its impulse boxed to the effort limit. Converges to the spring's law
    /// where the PGS iterations suffice; one row per joint per step.
    ImplicitMotor,
    /// Isaac Lab's explicit actuator: `τ = clamp(kp·(q* − q) − kd·q̇, ±effort)` from the state at the
    /// start of each physics step, applied as a joint torque. Exact and simple, but explicit damping is
    /// unstable where `kd·dt` exceeds about twice a joint's effective inertia (the H1's ankles and
    /// elbows at dt = 5 ms): kept for comparison.
    ExplicitPd,
}

/// When a joint's limit constraint row is handed to rapier's solver.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LimitRows {
    /// Only in a step that starts with the joint beyond its limit: the only steps in which rapier's row
    /// can push (its impulse bounds are zero otherwise). Same motion, fewer rows. The default.
    #[default]
    BeyondLimit,
    /// Every step, as rapier does for a joint built with limits: kept for comparison.
    Always,
}

/// Which of the robot's bodies rapier pairs with the ground.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GroundPairs {
    /// A body's colliders are paired with the ground only in a step that starts with the body within
    /// reach of it ([`GROUND_PAIR_MARGIN`] beyond its colliders' extent below its origin and what its
    /// velocity can carry it down in the step). The ground is a half-space, whose bounding box is
    /// infinite: the broad phase would otherwise pair it with every collider, and the narrow phase
    /// update each pair, every step. The same contacts; the default.
    #[default]
    NearGround,
    /// Every collider paired with the ground in every step: kept for comparison.
    Always,
}

/// How far (m) above the ground a body's lowest point may be and still be paired with it under
/// [`GroundPairs::NearGround`]: five times rapier's prediction distance, within which its contacts
/// begin.
pub const GROUND_PAIR_MARGIN: f64 = 0.1;

/// Settings of the physics engine, the same for every environment.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SimConfig {
    /// The physics engine. The solver fields below (iterations, contact spring, actuator rows, CCD, ground
    /// pairs) are rapier's; MuJoCo runs its own defaults (see docs/simulation.md).
    pub engine: super::Engine,
    /// Physics time step (s).
    pub dt: f64,
    /// Physics steps per control step.
    pub decimation: usize,
    /// Rapier's solver iterations (substeps) per physics step.
    pub solver_iterations: usize,
    /// Projected Gauss-Seidel iterations inside each solver iteration.
    pub pgs_iterations: usize,
    /// Stabilisation (position-error) iterations inside each solver iteration.
    pub stabilization_iterations: usize,
    /// Natural frequency (Hz) of the ground contact's spring; stiffer than rapier's default, or the feet
    /// sink and the robot creeps.
    pub contact_natural_frequency: f64,
    /// Damping ratio of the ground contact's spring.
    pub contact_damping_ratio: f64,
    /// Collisions between the robot's own bodies (never between a parent and its child).
    pub self_collision: bool,
    pub actuator: Actuator,
    pub limit_rows: LimitRows,
    /// Rapier's continuous collision detection (sweeps of fast bodies against the ground). The ground is
    /// a half-space, which no link can tunnel through, so it is off by default.
    pub ccd: bool,
    pub ground_pairs: GroundPairs,
    /// The body whose centre of mass [`PhysicsParams::torso_com_offset`] moves.
    pub torso_body: String,
    /// Gravity along −z (m/s²).
    pub gravity: f64,
}

impl Default for SimConfig {
    fn default() -> Self {
        SimConfig {
            engine: super::Engine::Rapier,
            dt: 0.005,
            decimation: 4,
            solver_iterations: 1,
            pgs_iterations: 4,
            stabilization_iterations: 1,
            contact_natural_frequency: 240.0,
            contact_damping_ratio: 10.0,
            self_collision: false,
            actuator: Actuator::ImplicitSpring,
            limit_rows: LimitRows::BeyondLimit,
            ccd: false,
            ground_pairs: GroundPairs::NearGround,
            torso_body: "torso_link".to_string(),
            gravity: 9.81,
        }
    }
}

impl SimConfig {
    /// Checks every field's range and that this build has the engine; the error names the field.
    pub fn validate(&self) -> Result<(), SimError> {
        if !self.engine.is_available() {
            return Err(SimError::EngineUnavailable(self.engine));
        }
        self.validate_fields()
    }

    /// [`SimConfig::validate`] without the engine's availability.
    pub(super) fn validate_fields(&self) -> Result<(), SimError> {
        let err = |field, message: &str| {
            Err(SimError::Config {
                field,
                message: message.to_string(),
            })
        };
        if !(self.dt.is_finite() && self.dt > 0.0 && self.dt <= 0.05) {
            return err("dt", "must be in (0, 0.05] s");
        }
        if self.decimation == 0 {
            return err("decimation", "must be at least 1");
        }
        if self.solver_iterations == 0 || self.solver_iterations > 64 {
            return err("solver_iterations", "must be in 1..=64");
        }
        if self.pgs_iterations == 0 || self.pgs_iterations > 256 {
            return err("pgs_iterations", "must be in 1..=256");
        }
        if self.stabilization_iterations > 64 {
            return err("stabilization_iterations", "must be in 0..=64");
        }
        if !(self.contact_natural_frequency.is_finite() && self.contact_natural_frequency > 0.0) {
            return err("contact_natural_frequency", "must be a positive number of Hz");
        }
        if !(self.contact_damping_ratio.is_finite() && self.contact_damping_ratio >= 0.0) {
            return err("contact_damping_ratio", "must be finite and non-negative");
        }
        if !(self.gravity.is_finite() && self.gravity >= 0.0) {
            return err("gravity", "must be finite and non-negative");
        }
        Ok(())
    }

    /// Control period (s): `dt · decimation`.
    pub fn control_dt(&self) -> f64 {
        self.dt * self.decimation as f64
    }
}

/// Physical parameters of one environment, set at reset (domain randomisation).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PhysicsParams {
    /// Coulomb friction coefficient of every contact (feet and ground alike).
    pub friction: f64,
    /// Mass multiplier per body (indexed like `RobotModel::bodies`); inertia scales with it.
    pub mass_scales: Vec<f64>,
    /// Shift of the torso body's centre of mass, in its frame (m).
    pub torso_com_offset: DVec3,
    /// Stiffness multiplier per joint (in `RobotModel::joints` order).
    pub stiffness_scales: Vec<f64>,
    /// Damping multiplier per joint.
    pub damping_scales: Vec<f64>,
}

impl PhysicsParams {
    /// The model's own parameters: friction 1, every scale 1, no offset.
    pub fn nominal(model: &RobotModel) -> PhysicsParams {
        PhysicsParams {
            friction: 1.0,
            mass_scales: vec![1.0; model.bodies.len()],
            torso_com_offset: DVec3::ZERO,
            stiffness_scales: vec![1.0; model.num_joints()],
            damping_scales: vec![1.0; model.num_joints()],
        }
    }

    /// The gains under which the robot stands on fixed default targets, without a policy supplying the
    /// balance (the standing tests and `sim_bench`): the legs' stiffness ×5 and damping ×3, the ankles'
    /// stiffness ×40. Their RL stiffness (20 N·m/rad) is a small fraction of the m·g·h ≈ 450 N·m/rad that
    /// holds a rigid inverted pendulum over the feet, and at ×15 the robot leans onto its toes and falls
    /// within 3 s; ×40 (800 N·m/rad, still clamped to the 40 N·m effort) holds.
    pub fn fixed_target_standing(model: &RobotModel) -> PhysicsParams {
        let mut params = PhysicsParams::nominal(model);
        for (j, joint) in model.joints.iter().enumerate() {
            if joint.lower_body {
                params.stiffness_scales[j] = if joint.name.contains("ankle") { 40.0 } else { 5.0 };
                params.damping_scales[j] = 3.0;
            }
        }
        params
    }

    /// Checks lengths against the model and ranges; the error names the field.
    pub fn validate(&self, model: &RobotModel) -> Result<(), SimError> {
        let err = |field, message: String| Err(SimError::Params { field, message });
        if !(self.friction.is_finite() && self.friction >= 0.0) {
            return err("friction", format!("{} must be finite and non-negative", self.friction));
        }
        if !self.torso_com_offset.is_finite() {
            return err("torso_com_offset", "must be finite".into());
        }
        let scales: [(&'static str, &[f64], usize, f64); 3] = [
            ("mass_scales", &self.mass_scales, model.bodies.len(), f64::MIN_POSITIVE),
            ("stiffness_scales", &self.stiffness_scales, model.num_joints(), 0.0),
            ("damping_scales", &self.damping_scales, model.num_joints(), 0.0),
        ];
        for (field, values, expected, min) in scales {
            if values.len() != expected {
                return err(field, format!("expected {expected} values, got {}", values.len()));
            }
            if let Some(i) = values.iter().position(|v| !(v.is_finite() && *v >= min)) {
                return err(
                    field,
                    format!("[{i}] = {} must be finite and at least {min}", values[i]),
                );
            }
        }
        Ok(())
    }
}
