//! The two physics engines behind one interface: [`Simulator`] is what an environment, the deployed loop
//! and the benchmarks drive; [`simulator`] builds the engine that `SimConfig::engine` names.

use hover_core::kinematics::Twist;
use hover_core::math::{DVec3, Pose};
use hover_core::robot::RobotModel;
use hover_core::state::RobotState;
use serde::{Deserialize, Serialize};

use super::config::{PhysicsParams, SimConfig};
use super::{RobotSim, SimError};

/// Which physics engine steps the robot.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Engine {
    /// Rapier (pure Rust): the default.
    #[default]
    Rapier,
    /// MuJoCo's C library through `mujoco-rs` (the `mujoco` cargo feature), on an MJCF generated from the
    /// same robot model: for sim2sim evaluation and as a faster engine.
    Mujoco,
}

impl Engine {
    /// Whether this build carries the engine.
    pub fn is_available(self) -> bool {
        match self {
            Engine::Rapier => true,
            Engine::Mujoco => cfg!(feature = "mujoco"),
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Engine::Rapier => "rapier",
            Engine::Mujoco => "mujoco",
        }
    }
}

impl std::str::FromStr for Engine {
    type Err = SimError;

    fn from_str(s: &str) -> Result<Engine, SimError> {
        match s {
            "rapier" => Ok(Engine::Rapier),
            "mujoco" => Ok(Engine::Mujoco),
            other => Err(SimError::Config {
                field: "engine",
                message: format!("'{other}' is not an engine (rapier, mujoco)"),
            }),
        }
    }
}

impl std::fmt::Display for Engine {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.pad(self.name())
    }
}

/// Builds the engine `config.engine` names, the robot standing in its default pose at its spawn height.
pub fn simulator(
    model: &RobotModel,
    config: &SimConfig,
    params: &PhysicsParams,
) -> Result<Box<dyn Simulator>, SimError> {
    match config.engine {
        Engine::Rapier => Ok(Box::new(RobotSim::new(model, config, params)?)),
        #[cfg(feature = "mujoco")]
        Engine::Mujoco => Ok(Box::new(super::MujocoSim::new(model, config, params)?)),
        #[cfg(not(feature = "mujoco"))]
        Engine::Mujoco => Err(SimError::EngineUnavailable(Engine::Mujoco)),
    }
}

/// One environment: the robot on a flat ground, driven by joint position targets through the PD law
/// `τ = kp·(q* − q) − (kd + kp·dt)·q̇⁺` bounded by each joint's effort (see docs/simulation.md for how
/// each engine realises it). Every engine keeps these contracts, which `actor/tests/integration/sim_*.rs`
/// check on each: the state it is given is the state it reports, the same inputs give bit-identical
/// trajectories, no applied torque exceeds its effort, body frames are the model's link frames.
pub trait Simulator: Send {
    fn engine(&self) -> Engine;

    fn model(&self) -> &RobotModel;

    fn config(&self) -> &SimConfig;

    fn physics_params(&self) -> &PhysicsParams;

    /// Replaces friction, masses, the torso's centre of mass and the PD gain scales.
    fn set_physics_params(&mut self, params: &PhysicsParams) -> Result<(), SimError>;

    /// Puts the robot in `state` with no memory of the previous one (contact warm starts included), so a
    /// reset simulator steps exactly as a fresh one from the same state. The targets are kept.
    fn reset(&mut self, state: &RobotState) -> Result<(), SimError>;

    /// Puts the robot in `state`; an engine may keep its solver's warm start.
    fn set_state(&mut self, state: &RobotState) -> Result<(), SimError>;

    /// The generalised state.
    fn state(&self) -> RobotState {
        let mut state = RobotState {
            root: Pose::IDENTITY,
            root_twist: Twist::default(),
            q: Vec::new(),
            qd: Vec::new(),
        };
        self.read_state(&mut state);
        state
    }

    /// [`state`](Self::state) into `state`, reusing its joint vectors (the per-step path).
    fn read_state(&self, state: &mut RobotState);

    /// Joint angles in model order.
    fn joint_positions(&self) -> Vec<f64>;

    /// Sets the PD position targets (model joint order), clamped to the joint limits. Non-finite targets
    /// are refused and the previous ones kept.
    fn set_joint_targets(&mut self, targets: &[f64]) -> Result<(), SimError>;

    /// Sets an extra torque per joint (N·m) added to the PD law from the next step on (torque noise),
    /// each clamped to ±effort; the PD's own bound shrinks to `effort − |offset|`.
    fn set_joint_torque_offsets(&mut self, offsets: &[f64]) -> Result<(), SimError>;

    /// The targets in force, clamped to the joint limits.
    fn joint_targets(&self) -> &[f64];

    /// One physics step of `config.dt`.
    fn step(&mut self);

    /// Sets the targets, then runs `config.decimation` physics steps.
    fn step_control(&mut self, targets: &[f64]) -> Result<(), SimError> {
        self.set_joint_targets(targets)?;
        for _ in 0..self.config().decimation {
            self.step();
        }
        Ok(())
    }

    /// The torque each joint's actuator applied during the last physics step (N·m, model joint order),
    /// torque offsets included; always within ±effort.
    fn applied_torques(&self) -> &[f64];

    /// World pose of every body frame (indexed like `RobotModel::bodies`).
    fn body_poses(&self) -> Vec<Pose>;

    /// World twist of every body frame's origin.
    fn body_twists(&self) -> Vec<Twist>;

    /// Writes [`body_poses`](Self::body_poses) and [`body_twists`](Self::body_twists) of the current
    /// state from the engine's own kinematics where the engine computes them anyway for its next step,
    /// and returns `true`; returns `false`, leaving both untouched, where the caller had better compute
    /// them by the model's kinematics (`hover_core::kinematics`) from the state.
    fn engine_body_frames_into(&mut self, _poses: &mut Vec<Pose>, _twists: &mut Vec<Twist>) -> bool {
        false
    }

    /// The ground's contact force on every body during the last physics step (N, world frame), indexed
    /// like `RobotModel::bodies`; `out` is overwritten.
    fn ground_contact_forces(&self, out: &mut [DVec3]);

    /// The ground's contact force on each foot during the last physics step, in `RobotModel::feet` order.
    fn foot_contact_forces(&self) -> Vec<DVec3> {
        let mut per_body = vec![DVec3::ZERO; self.model().bodies.len()];
        self.ground_contact_forces(&mut per_body);
        self.model().feet.iter().map(|&f| per_body[f]).collect()
    }

    /// Bodies other than the feet that touch the ground (sorted, without repeats).
    fn non_foot_ground_contacts(&self) -> Vec<usize>;

    /// True when a body other than a foot touches the ground.
    fn non_foot_ground_contact(&self) -> bool {
        !self.non_foot_ground_contacts().is_empty()
    }

    /// A push that sets the root's horizontal velocity to `v.x`, `v.y` (m/s, world), keeping its vertical
    /// velocity and every joint's.
    fn set_root_horizontal_velocity(&mut self, v: DVec3) -> Result<(), SimError>;

    /// A push: adds `dv` (m/s, world) to the velocity of the whole robot.
    fn apply_root_push(&mut self, dv: DVec3) -> Result<(), SimError>;

    /// Physics steps taken again because an actuator came out above its effort (an impact).
    fn retaken_steps(&self) -> u64;
}
