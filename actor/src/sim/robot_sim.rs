//! [`RobotSim`]: one environment's rapier world, driven by joint position targets.

use hover_core::kinematics::Twist;
use hover_core::math::{DVec3, Pose};
use hover_core::robot::RobotModel;
use hover_core::state::RobotState;
use rapier3d::dynamics::MultibodyJoint;
use rapier3d::prelude::*;

use super::build::{self, BuiltWorld};
use super::config::{Actuator, GroundPairs, LimitRows, PhysicsParams, SimConfig, GROUND_PAIR_MARGIN};
use super::engine::{Engine, Simulator};
use super::{contacts, convert, inputs, SimError};

/// Index of the revolute degree of freedom in a multibody joint's spatial coordinates (rapier's AngX).
const REVOLUTE_COORD: usize = 3;

/// Under [`Actuator::ImplicitSpring`], a joint whose PD torque (estimated from the step's start state)
/// plus its torque offset exceeds this fraction of the effort is driven by the capped motor row for the
/// step. The margin covers the change of velocity within one step, which the estimate cannot see.
const SPRING_EFFORT_FRACTION: f64 = 0.8;

/// What drives a joint during the current physics step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Drive {
    /// Rapier's implicit joint spring and per-DoF damping: the exact PD law, no constraint row.
    Spring,
    /// The force-based motor row, boxed to the effort (also the joint without gains: a zero box).
    Motor,
    /// A torque applied from outside the solver (the explicit PD).
    External,
}

/// One environment: the robot on a flat ground, stepped by rapier.
///
/// # Actuation
/// Both implicit actuators apply the backward-Euler PD `τ = kp·(q* − q) − (kd + kp·dt)·q̇⁺` (q the
/// position at the start of the step, q̇⁺ the velocity at its end), which is `kp·(q* − q⁺) − kd·q̇⁺`,
/// stable at any gain and never above the effort. By default ([`Actuator::ImplicitSpring`]) it is
/// rapier's implicit joint spring and damper, exact and without a constraint row; a joint that may
/// saturate in the coming step takes rapier's `MotorModel::ForceBased` motor row instead, whose impulse
/// is boxed to `effort · dt` ([`Actuator::ImplicitMotor`] uses that row on every joint). Rapier reports
/// neither, so [`RobotSim::applied_torques`] evaluates the law; a test holds it to the velocity change
/// the solver produced. The explicit alternative ([`Actuator::ExplicitPd`], Isaac Lab's explicit
/// actuator) is exact by construction but unstable for the H1's light ankles and forearms at dt = 5 ms
/// with the RL damping (`kd·dt > 2·I`); see docs/simulation.md.
///
/// A joint's limit row is emitted only in a step that starts with the joint beyond its limit: rapier's
/// limit row has zero impulse bounds otherwise, so the other rows would cost a dense solve each for
/// nothing. The multibody's passive damping is the URDF's (zero), not rapier's default 0.1 N·m·s/rad on
/// every angular degree of freedom, the floating base's included.
pub struct RobotSim {
    model: RobotModel,
    config: SimConfig,
    params: PhysicsParams,
    world: PhysicsWorld,
    ground: ColliderHandle,
    bodies: Vec<RigidBodyHandle>,
    multibody: MultibodyIndex,
    links: Vec<usize>,
    pub(super) dofs: Vec<usize>,
    torso: usize,
    stiffness: Vec<f64>,
    damping: Vec<f64>,
    targets: Vec<f64>,
    torques: Vec<f64>,
    drives: Vec<Drive>,
    retaken_steps: u64,
    /// Joint positions and velocities at the start of the current physics step (reused buffers).
    q_before: Vec<f64>,
    qd_before: Vec<f64>,
    /// Extra torque per joint added outside the PD law (domain-randomised torque noise).
    torque_offsets: Vec<f64>,
    body_colliders: Vec<Vec<ColliderHandle>>,
    body_reach: Vec<Real>,
}

impl RobotSim {
    /// Builds the world with the robot standing in its default pose at its spawn height.
    pub fn new(model: &RobotModel, config: &SimConfig, params: &PhysicsParams) -> Result<RobotSim, SimError> {
        config.validate()?;
        params.validate(model)?;
        for j in &model.joints {
            let valid = [j.lower, j.upper, j.effort, j.stiffness, j.damping, j.default_position]
                .iter()
                .all(|v| v.is_finite())
                && j.lower <= j.upper
                && j.effort >= 0.0;
            if !valid {
                return Err(SimError::Model(format!(
                    "joint '{}' has invalid limits or gains",
                    j.name
                )));
            }
        }
        let torso = model.body_index(&config.torso_body).ok_or_else(|| SimError::Config {
            field: "torso_body",
            message: format!("'{}' is not a body of robot '{}'", config.torso_body, model.name),
        })?;
        let BuiltWorld {
            world,
            ground,
            bodies,
            multibody,
            links,
            dofs,
            body_colliders,
            body_reach,
        } = build::build_world(model, config, params)?;
        let n = model.num_joints();
        let mut sim = RobotSim {
            model: model.clone(),
            config: config.clone(),
            params: params.clone(),
            world,
            ground,
            bodies,
            multibody,
            links,
            dofs,
            torso,
            stiffness: vec![0.0; n],
            damping: vec![0.0; n],
            targets: model.default_q(),
            torques: vec![0.0; n],
            drives: vec![Drive::Motor; n],
            retaken_steps: 0,
            q_before: vec![0.0; n],
            qd_before: vec![0.0; n],
            torque_offsets: vec![0.0; n],
            body_colliders,
            body_reach,
        };
        sim.update_gains();
        sim.set_state(&RobotState::default_standing(model))?;
        Ok(sim)
    }

    fn read_joint_positions(&self, q: &mut [f64]) {
        let mb = self.multibody();
        for (value, joint) in q.iter_mut().zip(&self.model.joints) {
            *value = mb
                .link(self.links[joint.body])
                .map_or(0.0, |l| l.joint().coords()[REVOLUTE_COORD] as f64);
        }
    }

    fn read_joint_velocities(&self, qd: &mut [f64]) {
        let v = self.multibody().generalized_velocity();
        for (value, &dof) in qd.iter_mut().zip(&self.dofs) {
            *value = v[dof] as f64;
        }
    }

    /// The spring actuator's step. A spring's torque depends on the velocity at the end of the step, which
    /// an impact can change more than the choice of drives foresaw: a step in which a spring came out
    /// above its effort is taken again from the same start, with the motor row on that joint.
    fn step_springs(&mut self) {
        self.choose_drives();
        let start = self.drives.contains(&Drive::Spring).then(|| self.state());
        loop {
            self.apply_torque_offsets();
            self.world.step();
            self.update_implicit_torques();
            let Some(start) = &start else { return };
            let mut over = false;
            for (j, joint) in self.model.joints.iter().enumerate() {
                if self.drives[j] == Drive::Spring && self.torques[j].abs() > joint.effort {
                    self.drives[j] = Drive::Motor;
                    over = true;
                }
            }
            // Each retake moves at least one joint to its motor row, so this ends.
            if !over || self.set_state(start).is_err() {
                return;
            }
            self.retaken_steps += 1;
        }
    }

    /// Pairs each body's colliders with the ground only while the body is within reach of it
    /// ([`GroundPairs::NearGround`]): its lowest possible point this step (its origin's height less its
    /// colliders' reach and what its velocity carries it down in a step) below [`GROUND_PAIR_MARGIN`].
    fn update_ground_pairs(&mut self) {
        if self.config.ground_pairs == GroundPairs::Always {
            return;
        }
        let dt = self.config.dt as Real;
        for (body, &handle) in self.bodies.iter().enumerate() {
            let colliders = &self.body_colliders[body];
            let Some(&first) = colliders.first() else {
                continue;
            };
            let rb = &self.world.bodies[handle];
            let reach = self.body_reach[body];
            let descent = ((-rb.linvel().z).max(0.0) + rb.angvel().length() * reach) * dt;
            let near = rb.translation().z - reach - descent < GROUND_PAIR_MARGIN as Real;
            // Read before writing: a mutable access marks the collider modified for the broad phase.
            if build::touches_ground(self.world.colliders[first].collision_groups()) != near {
                let groups = build::robot_groups(&self.config, near);
                for &collider in colliders {
                    self.world.colliders[collider].set_collision_groups(groups);
                }
            }
        }
    }

    fn apply_torque_offsets(&mut self) {
        if self.torque_offsets.iter().any(|&t| t != 0.0) {
            self.apply_joint_couples(true);
        }
    }

    fn body_pose(&self, body: usize) -> Pose {
        let mb = self.multibody();
        mb.link(self.links[body])
            .map_or(Pose::IDENTITY, |l| convert::dpose(l.local_to_world()))
    }

    pub(super) fn multibody(&self) -> &Multibody {
        &self.world.multibody_joints[self.multibody]
    }

    fn multibody_mut(&mut self) -> &mut Multibody {
        multibody_in(&mut self.world.multibody_joints, self.multibody)
    }

    fn update_gains(&mut self) {
        for (j, joint) in self.model.joints.iter().enumerate() {
            self.stiffness[j] = joint.stiffness * self.params.stiffness_scales[j];
            self.damping[j] = joint.damping * self.params.damping_scales[j];
        }
        self.update_motors();
    }

    /// Writes targets and gains into each joint's drive for the coming step: the spring and damper, or
    /// the motor row (disabled under the explicit actuator).
    fn update_motors(&mut self) {
        let actuator = self.config.actuator;
        let mb = multibody_in(&mut self.world.multibody_joints, self.multibody);
        for (j, joint) in self.model.joints.iter().enumerate() {
            let Some(link) = mb.link_mut(self.links[joint.body]) else {
                continue;
            };
            let (kp, kd, target) = (self.stiffness[j], self.damping[j], self.targets[j]);
            // A motor without gains would be a velocity lock (a brake up to its bound): switch it off.
            let has_gains = kp > 0.0 || kd > 0.0;
            let drive = match actuator {
                Actuator::ExplicitPd => Drive::External,
                Actuator::ImplicitMotor => Drive::Motor,
                Actuator::ImplicitSpring => self.drives[j],
            };
            let spring = drive == Drive::Spring && has_gains;
            link.joint
                .set_spring(REVOLUTE_COORD, if spring { kp as Real } else { 0.0 }, target as Real);
            if drive == Drive::Motor && has_gains {
                let bound = (joint.effort - self.torque_offsets[j].abs()).max(0.0);
                link.joint
                    .data
                    .set_motor_position(JointAxis::AngX, target as Real, kp as Real, kd as Real)
                    .set_motor_max_force(JointAxis::AngX, bound as Real);
            } else {
                link.joint.data.motor_axes.remove(JointAxesMask::ANG_X);
            }
        }
        let damping = mb.damping_mut();
        damping.fill(0.0);
        for (j, &dof) in self.dofs.iter().enumerate() {
            let has_gains = self.stiffness[j] > 0.0 || self.damping[j] > 0.0;
            if actuator == Actuator::ImplicitSpring && self.drives[j] == Drive::Spring && has_gains {
                damping[dof] = self.damping[j] as Real;
            }
        }
    }

    /// Under the spring actuator: the spring for every joint whose PD torque stays well inside its
    /// effort in the coming step, the capped motor row for the others, and for a joint beyond its limit
    /// (rapier's motor row then drives it back towards the range, which a spring does not).
    fn choose_drives(&mut self) {
        let dt = self.config.dt;
        let mut changed = false;
        for (j, joint) in self.model.joints.iter().enumerate() {
            let (kp, kd, q) = (self.stiffness[j], self.damping[j], self.q_before[j]);
            let estimate = kp * (self.targets[j] - q) - (kd + kp * dt) * self.qd_before[j];
            let spring = estimate.abs() + self.torque_offsets[j].abs() <= SPRING_EFFORT_FRACTION * joint.effort
                && (joint.lower..=joint.upper).contains(&q);
            let drive = if spring { Drive::Spring } else { Drive::Motor };
            changed |= drive != self.drives[j];
            self.drives[j] = drive;
        }
        if changed {
            self.update_motors();
        }
    }

    /// Emits a joint's limit row only in a step that starts with the joint beyond its limit, the only
    /// case in which rapier's row can apply an impulse.
    fn update_limit_rows(&mut self) {
        let always = self.config.limit_rows == LimitRows::Always;
        let mb = multibody_in(&mut self.world.multibody_joints, self.multibody);
        for (j, joint) in self.model.joints.iter().enumerate() {
            let Some(link) = mb.link_mut(self.links[joint.body]) else {
                continue;
            };
            let q = self.q_before[j];
            if always || q < joint.lower || q > joint.upper {
                link.joint.data.limit_axes.insert(JointAxesMask::ANG_X);
            } else {
                link.joint.data.limit_axes.remove(JointAxesMask::ANG_X);
            }
        }
    }

    /// The PD law the implicit drives apply, from the step's start position and end velocity: exact for
    /// a spring, what a motor row converges to (boxed to the effort) for a motor.
    fn update_implicit_torques(&mut self) {
        let v = self.world.multibody_joints[self.multibody].generalized_velocity();
        let dt = self.config.dt;
        for (j, joint) in self.model.joints.iter().enumerate() {
            let (kp, kd) = (self.stiffness[j], self.damping[j]);
            let velocity_after = v[self.dofs[j]] as f64;
            let tau = kp * (self.targets[j] - self.q_before[j]) - (kd + kp * dt) * velocity_after;
            let offset = self.torque_offsets[j];
            let has_gains = kp > 0.0 || kd > 0.0;
            self.torques[j] = match (has_gains, self.drives[j], self.config.actuator) {
                (false, _, _) => offset,
                (true, Drive::Spring, Actuator::ImplicitSpring) => tau + offset,
                (true, _, _) => {
                    let bound = (joint.effort - offset.abs()).max(0.0);
                    tau.clamp(-bound, bound) + offset
                }
            };
        }
    }

    /// Applies, as a couple on each joint's child and parent, `self.torques` (explicit PD) or only the
    /// torque offsets (`offsets_only`, the implicit motor adding its own torque in the solver).
    fn apply_joint_couples(&mut self, offsets_only: bool) {
        for &handle in &self.bodies {
            self.world.bodies[handle].reset_torques(false);
        }
        for (j, joint) in self.model.joints.iter().enumerate() {
            let tau = if offsets_only {
                self.torque_offsets[j]
            } else {
                self.torques[j]
            };
            let child = joint.body;
            let Some(parent) = self.model.bodies[child].parent else {
                continue;
            };
            let axis = self.body_pose(child).rotation * joint.axis;
            let torque = convert::vector(axis * tau);
            self.world.bodies[self.bodies[child]].add_torque(torque, false);
            self.world.bodies[self.bodies[parent]].add_torque(-torque, false);
        }
    }
}

impl Simulator for RobotSim {
    fn engine(&self) -> Engine {
        Engine::Rapier
    }

    fn model(&self) -> &RobotModel {
        &self.model
    }

    fn config(&self) -> &SimConfig {
        &self.config
    }

    fn physics_params(&self) -> &PhysicsParams {
        &self.params
    }

    fn set_physics_params(&mut self, params: &PhysicsParams) -> Result<(), SimError> {
        params.validate(&self.model)?;
        self.params = params.clone();
        let friction = params.friction as Real;
        for (_, collider) in self.world.colliders.iter_mut() {
            collider.set_friction(friction);
        }
        for (index, body) in self.model.bodies.iter().enumerate() {
            let offset = build::com_offset(index, self.torso, params);
            let mprops = build::mass_properties(body, params.mass_scales[index], offset)?;
            self.world.bodies[self.bodies[index]].set_additional_mass_properties(mprops, false);
        }
        self.update_gains();
        let state = self.state();
        self.set_state(&state)
    }

    fn reset(&mut self, state: &RobotState) -> Result<(), SimError> {
        let built = build::build_world(&self.model, &self.config, &self.params)?;
        self.world = built.world;
        self.ground = built.ground;
        self.bodies = built.bodies;
        self.multibody = built.multibody;
        self.links = built.links;
        self.dofs = built.dofs;
        self.body_colliders = built.body_colliders;
        self.body_reach = built.body_reach;
        self.update_motors();
        self.set_state(state)
    }

    fn set_state(&mut self, state: &RobotState) -> Result<(), SimError> {
        inputs::check_state(state, self.model.num_joints())?;
        let root = Pose::new(state.root.translation, state.root.rotation.normalize());
        self.world.bodies[self.bodies[0]].set_position(convert::pose(&root), false);
        let mb = multibody_in(&mut self.world.multibody_joints, self.multibody);
        for (j, joint) in self.model.joints.iter().enumerate() {
            let Some(link) = mb.link_mut(self.links[joint.body]) else {
                continue;
            };
            let data = link.joint.data;
            link.joint = MultibodyJoint::new(data, false);
            link.joint.apply_displacement(&[state.q[j] as Real]);
        }
        let (bodies, multibody_joints) = (&mut self.world.bodies, &mut self.world.multibody_joints);
        let mb = multibody_in(multibody_joints, self.multibody);
        mb.forward_kinematics(bodies, true);
        mb.update_rigid_bodies(bodies, true);

        let root_com = convert::dvec3(bodies[self.bodies[0]].mass_properties().world_com);
        let omega = state.root_twist.angular;
        let com_velocity = state.root_twist.linear + omega.cross(root_com - root.translation);
        let mut v = mb.generalized_velocity_mut();
        v.fill(0.0);
        for (k, value) in com_velocity.to_array().into_iter().chain(omega.to_array()).enumerate() {
            v[k] = value as Real;
        }
        for (j, &qd) in state.qd.iter().enumerate() {
            v[self.dofs[j]] = qd as Real;
        }
        self.torques.fill(0.0);
        // The joints were recreated, springs and motors with them.
        self.update_motors();
        Ok(())
    }

    fn read_state(&self, state: &mut RobotState) {
        let mb = self.multibody();
        let root = self.body_pose(0);
        let v = mb.generalized_velocity();
        let com_velocity = DVec3::new(v[0] as f64, v[1] as f64, v[2] as f64);
        let omega = DVec3::new(v[3] as f64, v[4] as f64, v[5] as f64);
        let root_com = convert::dvec3(self.world.bodies[self.bodies[0]].mass_properties().world_com);
        state.root = root;
        state.root_twist = Twist {
            linear: com_velocity + omega.cross(root.translation - root_com),
            angular: omega,
        };
        state.q.resize(self.model.num_joints(), 0.0);
        self.read_joint_positions(&mut state.q);
        state.qd.resize(self.model.num_joints(), 0.0);
        self.read_joint_velocities(&mut state.qd);
    }

    fn joint_positions(&self) -> Vec<f64> {
        let mut q = vec![0.0; self.model.num_joints()];
        self.read_joint_positions(&mut q);
        q
    }

    fn set_joint_targets(&mut self, targets: &[f64]) -> Result<(), SimError> {
        inputs::set_targets(&self.model, targets, &mut self.targets)?;
        self.update_motors();
        Ok(())
    }

    fn set_joint_torque_offsets(&mut self, offsets: &[f64]) -> Result<(), SimError> {
        inputs::set_torque_offsets(&self.model, offsets, &mut self.torque_offsets)?;
        if self.torque_offsets.iter().all(|&t| t == 0.0) {
            for &handle in &self.bodies {
                self.world.bodies[handle].reset_torques(false);
            }
        }
        self.update_motors();
        Ok(())
    }

    fn joint_targets(&self) -> &[f64] {
        &self.targets
    }

    fn step(&mut self) {
        let (mut q, mut qd) = (std::mem::take(&mut self.q_before), std::mem::take(&mut self.qd_before));
        self.read_joint_positions(&mut q);
        self.read_joint_velocities(&mut qd);
        (self.q_before, self.qd_before) = (q, qd);
        self.update_limit_rows();
        self.update_ground_pairs();
        match self.config.actuator {
            Actuator::ExplicitPd => {
                for (j, joint) in self.model.joints.iter().enumerate() {
                    let pd =
                        self.stiffness[j] * (self.targets[j] - self.q_before[j]) - self.damping[j] * self.qd_before[j];
                    self.torques[j] = (pd + self.torque_offsets[j]).clamp(-joint.effort, joint.effort);
                }
                self.apply_joint_couples(false);
                self.world.step();
            }
            Actuator::ImplicitMotor => {
                self.apply_torque_offsets();
                self.world.step();
                self.update_implicit_torques();
            }
            Actuator::ImplicitSpring => self.step_springs(),
        }
    }

    fn retaken_steps(&self) -> u64 {
        self.retaken_steps
    }

    fn applied_torques(&self) -> &[f64] {
        &self.torques
    }

    fn body_poses(&self) -> Vec<Pose> {
        (0..self.bodies.len()).map(|b| self.body_pose(b)).collect()
    }

    fn body_twists(&self) -> Vec<Twist> {
        let mb = self.multibody();
        let v = mb.generalized_velocity();
        (0..self.bodies.len())
            .map(|b| {
                let spatial = mb.body_jacobian(self.links[b]) * v;
                let com_velocity = DVec3::new(spatial[0] as f64, spatial[1] as f64, spatial[2] as f64);
                let omega = DVec3::new(spatial[3] as f64, spatial[4] as f64, spatial[5] as f64);
                let rb = &self.world.bodies[self.bodies[b]];
                let com = convert::dvec3(rb.mass_properties().world_com);
                let origin = convert::dvec3(rb.position().translation);
                Twist {
                    linear: com_velocity + omega.cross(origin - com),
                    angular: omega,
                }
            })
            .collect()
    }

    fn ground_contact_forces(&self, out: &mut [DVec3]) {
        out.fill(DVec3::ZERO);
        contacts::accumulate_ground_forces(
            &self.world.narrow_phase,
            &self.world.colliders,
            self.ground,
            self.config.dt,
            out,
        );
    }

    fn non_foot_ground_contacts(&self) -> Vec<usize> {
        let mut touching = Vec::new();
        contacts::for_each_ground_contact(&self.world.narrow_phase, &self.world.colliders, self.ground, |b| {
            if !self.model.feet.contains(&b) && !touching.contains(&b) {
                touching.push(b);
            }
        });
        touching.sort_unstable();
        touching
    }

    fn non_foot_ground_contact(&self) -> bool {
        let mut any = false;
        contacts::for_each_ground_contact(&self.world.narrow_phase, &self.world.colliders, self.ground, |b| {
            any |= !self.model.feet.contains(&b);
        });
        any
    }

    fn set_root_horizontal_velocity(&mut self, v: DVec3) -> Result<(), SimError> {
        inputs::check_push(v)?;
        let mb = self.multibody_mut();
        let mut velocity = mb.generalized_velocity_mut();
        velocity[0] = v.x as Real;
        velocity[1] = v.y as Real;
        Ok(())
    }

    fn apply_root_push(&mut self, dv: DVec3) -> Result<(), SimError> {
        inputs::check_push(dv)?;
        let mb = self.multibody_mut();
        let mut v = mb.generalized_velocity_mut();
        for (k, d) in dv.to_array().into_iter().enumerate() {
            v[k] += d as Real;
        }
        Ok(())
    }
}

fn multibody_in(joints: &mut MultibodyJointSet, index: MultibodyIndex) -> &mut Multibody {
    joints
        .get_multibody_mut(index)
        .expect("the robot's multibody lives as long as its world")
}
