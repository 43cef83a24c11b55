//! [`MujocoSim`]: one environment in MuJoCo (the `mujoco` feature), on the MJCF of [`super::mjcf`].

use hover_core::kinematics::{self, Twist};
use hover_core::math::{DQuat, DVec3, Pose};
use hover_core::robot::RobotModel;
use hover_core::state::RobotState;
use mujoco_rs::prelude::*;

use super::config::{Actuator, PhysicsParams, SimConfig};
use super::engine::{Engine, Simulator};
use super::{inputs, mjcf, SimError};

/// Free joint: 7 position coordinates (translation, quaternion w-first), 6 velocity coordinates (linear
/// in the world frame, angular in the body frame).
const ROOT_QPOS: usize = 7;
const ROOT_DOFS: usize = 6;

/// The model's nominal mass properties, which [`PhysicsParams`] scale and shift.
struct Nominal {
    mass: Vec<f64>,
    inertia: Vec<[f64; 3]>,
    ipos: Vec<[f64; 3]>,
}

/// One environment: the robot on a flat ground, stepped by MuJoCo.
///
/// # Actuation
/// One `position` actuator per joint with `kp` and `kv = kd + kp·dt` under MuJoCo's `implicitfast`
/// integrator, which treats the actuator's velocity derivative implicitly: the applied torque is
/// `kp·(q* − q) − (kd + kp·dt)·q̇⁺`, the law rapier's spring solves. The effort bound is applied to that
/// law, not to MuJoCo's start-of-step force: a step in which a joint's law came out above its effort is
/// taken again from the same start with that actuator held at its effort, as rapier's motor row boxes
/// the same law (MuJoCo's own force range would clamp the start-of-step force and drop the derivative,
/// a bang-bang drive on the stiff, fast ankles). Under the explicit PD the force range clamps, as
/// Isaac Lab's explicit actuator does. Torque offsets are generalised forces (`qfrc_applied`), and the
/// actuator's bound shrinks to `effort − |offset|`.
///
/// Body poses and twists are the model's forward kinematics of the state (MuJoCo's own `xpos` after a
/// step are those of the step's start).
pub struct MujocoSim {
    model: RobotModel,
    config: SimConfig,
    params: PhysicsParams,
    data: MjData<Box<MjModel>>,
    nominal: Nominal,
    /// MuJoCo body id of each model body.
    body_ids: Vec<usize>,
    /// Model body of each MuJoCo geom (`None` for the ground).
    geom_bodies: Vec<Option<usize>>,
    ground_geom: usize,
    qpos_adr: Vec<usize>,
    dof_adr: Vec<usize>,
    stiffness: Vec<f64>,
    damping: Vec<f64>,
    targets: Vec<f64>,
    torques: Vec<f64>,
    torque_offsets: Vec<f64>,
    /// Actuators held at ± their bound for the step being retaken (0: the PD law).
    held: Vec<f64>,
    retaken_steps: u64,
    /// Buffers for the start of the current step.
    q_before: Vec<f64>,
    qpos_before: Vec<f64>,
    qvel_before: Vec<f64>,
    warmstart_before: Vec<f64>,
    /// Whether MuJoCo's position and velocity stage (`mj_step1`: kinematics, contacts, velocities) is of
    /// the state in `data`. A step runs it for the state it starts from and then only the rest
    /// (`mj_step2`), so that the stage run early for [`Simulator::engine_body_frames_into`] is not run
    /// twice.
    first_stage_current: bool,
    /// The ground's contact force on each body in the last step and the bodies other than the feet it
    /// touched, kept when the first stage of the next step replaces MuJoCo's contacts with those of the
    /// new state (then `ground_contacts_kept`).
    kept_ground_forces: Vec<DVec3>,
    kept_non_foot_contacts: Vec<usize>,
    ground_contacts_kept: bool,
}

impl MujocoSim {
    /// Builds the world with the robot standing in its default pose at its spawn height.
    pub fn new(model: &RobotModel, config: &SimConfig, params: &PhysicsParams) -> Result<MujocoSim, SimError> {
        route_mujoco_messages();
        config.validate()?;
        params.validate(model)?;
        let xml = mjcf::mjcf(model, config, &PhysicsParams::nominal(model))?;
        let mj = MjModel::from_xml_string(&xml).map_err(|e| SimError::Mujoco(format!("the generated model: {e}")))?;
        let id = |kind: MjtObjBase, name: &str| {
            mj.name_to_id(kind, name)
                .ok_or_else(|| SimError::Mujoco(format!("'{name}' is missing from the generated model")))
        };
        let body_ids = model
            .bodies
            .iter()
            .map(|b| id(MjtObjBase::mjOBJ_BODY, &b.name))
            .collect::<Result<Vec<_>, _>>()?;
        let ground_geom = id(MjtObjBase::mjOBJ_GEOM, mjcf::GROUND)?;
        let geom_bodies = mj
            .geom_bodyid()
            .iter()
            .map(|&b| body_ids.iter().position(|&id| id == b as usize))
            .collect();
        let mut qpos_adr = Vec::with_capacity(model.num_joints());
        let mut dof_adr = Vec::with_capacity(model.num_joints());
        for joint in &model.joints {
            let j = id(MjtObjBase::mjOBJ_JOINT, &joint.name)?;
            qpos_adr.push(mj.jnt_qposadr()[j] as usize);
            dof_adr.push(mj.jnt_dofadr()[j] as usize);
        }
        let nominal = Nominal {
            mass: mj.body_mass().to_vec(),
            inertia: mj.body_inertia().to_vec(),
            ipos: mj.body_ipos().to_vec(),
        };
        let nv = mj.ffi().nv as usize;
        let nq = mj.ffi().nq as usize;
        let data = MjData::try_new(Box::new(mj)).map_err(|e| SimError::Mujoco(e.to_string()))?;
        let n = model.num_joints();
        let mut sim = MujocoSim {
            model: model.clone(),
            config: config.clone(),
            params: params.clone(),
            data,
            nominal,
            body_ids,
            geom_bodies,
            ground_geom,
            qpos_adr,
            dof_adr,
            stiffness: vec![0.0; n],
            damping: vec![0.0; n],
            targets: model.default_q(),
            torques: vec![0.0; n],
            torque_offsets: vec![0.0; n],
            held: vec![0.0; n],
            retaken_steps: 0,
            q_before: vec![0.0; n],
            qpos_before: vec![0.0; nq],
            qvel_before: vec![0.0; nv],
            warmstart_before: vec![0.0; nv],
            first_stage_current: false,
            kept_ground_forces: vec![DVec3::ZERO; model.bodies.len()],
            kept_non_foot_contacts: Vec::new(),
            ground_contacts_kept: false,
        };
        sim.write_params();
        sim.write_ctrl();
        sim.reset(&RobotState::default_standing(model))?;
        Ok(sim)
    }

    /// Writes masses, inertias, the torso's centre of mass, friction and gains into MuJoCo's model.
    fn write_params(&mut self) {
        let torso = self.model.body_index(&self.config.torso_body);
        for (j, joint) in self.model.joints.iter().enumerate() {
            self.stiffness[j] = joint.stiffness * self.params.stiffness_scales[j];
            self.damping[j] = joint.damping * self.params.damping_scales[j];
        }
        // SAFETY: only values change; every size, index and address table of the model stays as built.
        let mj = unsafe { self.data.model_mut() };
        for (index, &id) in self.body_ids.iter().enumerate() {
            let scale = self.params.mass_scales[index];
            mj.body_mass_mut()[id] = self.nominal.mass[id] * scale;
            mj.body_inertia_mut()[id] = self.nominal.inertia[id].map(|v| v * scale);
            let mut ipos = self.nominal.ipos[id];
            if Some(index) == torso {
                // The offset is in the body's frame, as is `body_ipos`.
                let offset = self.params.torso_com_offset;
                ipos = [ipos[0] + offset.x, ipos[1] + offset.y, ipos[2] + offset.z];
            }
            mj.body_ipos_mut()[id] = ipos;
        }
        for friction in mj.geom_friction_mut() {
            friction[0] = self.params.friction;
        }
        self.first_stage_current = false;
    }

    /// Writes each actuator's gains, bound and target for the coming step.
    fn write_ctrl(&mut self) {
        let config = self.config.clone();
        // SAFETY: only values change; every size, index and address table of the model stays as built.
        let mj = unsafe { self.data.model_mut() };
        for (j, joint) in self.model.joints.iter().enumerate() {
            let bound = (joint.effort - self.torque_offsets[j].abs()).max(0.0);
            let (kp, kd) = (self.stiffness[j], self.damping[j]);
            // Held at its bound: a constant force, no derivative.
            let (gain, bias) = if self.held[j] != 0.0 {
                (0.0, [self.held[j] * bound, 0.0, 0.0])
            } else {
                (kp, [0.0, -kp, -mjcf::actuator_damping(&config, kp, kd)])
            };
            // SAFETY: the parameters of an existing actuator, no address.
            unsafe {
                mj.actuator_gainprm_mut()[j][0] = gain;
                mj.actuator_biasprm_mut()[j][..3].copy_from_slice(&bias);
            }
            mj.actuator_forcerange_mut()[j] = force_range(&config, bound);
        }
        let ctrl = self.data.ctrl_mut();
        ctrl.copy_from_slice(&self.targets);
        let applied = self.data.qfrc_applied_mut();
        applied.fill(0.0);
        for (j, &offset) in self.torque_offsets.iter().enumerate() {
            applied[self.dof_adr[j]] = offset;
        }
    }

    /// Body poses and twists as MuJoCo's own forward kinematics computed them at its last pass (after
    /// [`Simulator::set_state`] or [`Simulator::reset`], the current state): what holds the generated
    /// MJCF's frames to the model's.
    pub fn mujoco_body_frames(&self) -> (Vec<Pose>, Vec<Twist>) {
        let (mut poses, mut twists) = (Vec::new(), Vec::new());
        self.write_mujoco_body_frames(&mut poses, &mut twists);
        (poses, twists)
    }

    /// [`mujoco_body_frames`](Self::mujoco_body_frames) into the given buffers.
    fn write_mujoco_body_frames(&self, poses: &mut Vec<Pose>, twists: &mut Vec<Twist>) {
        let (xpos, xquat) = (self.data.xpos(), self.data.xquat());
        poses.clear();
        poses.extend(self.body_ids.iter().map(|&id| {
            let (p, q) = (xpos[id], xquat[id]);
            Pose::new(DVec3::new(p[0], p[1], p[2]), DQuat::from_xyzw(q[1], q[2], q[3], q[0]))
        }));
        twists.clear();
        twists.extend(self.body_ids.iter().map(|&id| {
            // Angular then linear, at the body's origin, world-aligned.
            let v = self.data.object_velocity(MjtObjBase::mjOBJ_XBODY, id, false);
            Twist {
                linear: DVec3::new(v[3], v[4], v[5]),
                angular: DVec3::new(v[0], v[1], v[2]),
            }
        }));
    }

    fn root_rotation(&self) -> DQuat {
        let p = self.data.qpos();
        DQuat::from_xyzw(p[4], p[5], p[6], p[3]).normalize()
    }

    /// The law's torque per joint after a step, from the step's start position and end velocity.
    fn update_torques(&mut self) {
        let qvel = self.data.qvel();
        let force = self.data.actuator_force();
        for j in 0..self.model.num_joints() {
            let offset = self.torque_offsets[j];
            // The explicit PD and a held actuator apply what MuJoCo computed at the step start.
            let explicit = self.config.actuator == Actuator::ExplicitPd;
            let tau = if explicit || self.held[j] != 0.0 {
                force[j]
            } else {
                let (kp, kd) = (self.stiffness[j], self.damping[j]);
                let kv = mjcf::actuator_damping(&self.config, kp, kd);
                kp * (self.targets[j] - self.q_before[j]) - kv * qvel[self.dof_adr[j]]
            };
            self.torques[j] = tau + offset;
        }
    }

    fn save_step_start(&mut self) {
        self.qpos_before.copy_from_slice(self.data.qpos());
        self.qvel_before.copy_from_slice(self.data.qvel());
        self.warmstart_before.copy_from_slice(self.data.qacc_warmstart());
        for (q, &adr) in self.q_before.iter_mut().zip(&self.qpos_adr) {
            *q = self.qpos_before[adr];
        }
    }

    fn restore_step_start(&mut self) {
        self.data.qpos_mut().copy_from_slice(&self.qpos_before);
        self.data.qvel_mut().copy_from_slice(&self.qvel_before);
        self.data.qacc_warmstart_mut().copy_from_slice(&self.warmstart_before);
    }

    fn for_each_ground_contact(&self, mut f: impl FnMut(usize, usize)) {
        for (index, contact) in self.data.contact().iter().enumerate() {
            let [g1, g2] = contact.geom.map(|g| g as usize);
            let other = if g1 == self.ground_geom {
                g2
            } else if g2 == self.ground_geom {
                g1
            } else {
                continue;
            };
            if let Some(Some(body)) = self.geom_bodies.get(other) {
                f(index, *body);
            }
        }
    }
}

impl Simulator for MujocoSim {
    fn engine(&self) -> Engine {
        Engine::Mujoco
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
        self.write_params();
        self.write_ctrl();
        Ok(())
    }

    fn reset(&mut self, state: &RobotState) -> Result<(), SimError> {
        inputs::check_state(state, self.model.num_joints())?;
        self.data.reset();
        self.write_ctrl();
        self.set_state(state)
    }

    fn set_state(&mut self, state: &RobotState) -> Result<(), SimError> {
        inputs::check_state(state, self.model.num_joints())?;
        let rotation = state.root.rotation.normalize();
        let t = state.root.translation;
        let qpos = self.data.qpos_mut();
        qpos[..ROOT_QPOS].copy_from_slice(&[t.x, t.y, t.z, rotation.w, rotation.x, rotation.y, rotation.z]);
        for (&adr, &q) in self.qpos_adr.iter().zip(&state.q) {
            qpos[adr] = q;
        }
        let local_omega = rotation.inverse() * state.root_twist.angular;
        let v = state.root_twist.linear;
        let qvel = self.data.qvel_mut();
        qvel[..ROOT_DOFS].copy_from_slice(&[v.x, v.y, v.z, local_omega.x, local_omega.y, local_omega.z]);
        for (&adr, &qd) in self.dof_adr.iter().zip(&state.qd) {
            qvel[adr] = qd;
        }
        self.torques.fill(0.0);
        // Contacts and derived quantities of the new state, as a step would see them.
        self.data.forward();
        self.first_stage_current = true;
        self.ground_contacts_kept = false;
        Ok(())
    }

    fn read_state(&self, state: &mut RobotState) {
        let qpos = self.data.qpos();
        let qvel = self.data.qvel();
        let rotation = self.root_rotation();
        let local_omega = DVec3::new(qvel[3], qvel[4], qvel[5]);
        state.root = Pose::new(DVec3::new(qpos[0], qpos[1], qpos[2]), rotation);
        state.root_twist = Twist {
            linear: DVec3::new(qvel[0], qvel[1], qvel[2]),
            angular: rotation * local_omega,
        };
        state.q.clear();
        state.q.extend(self.qpos_adr.iter().map(|&adr| qpos[adr]));
        state.qd.clear();
        state.qd.extend(self.dof_adr.iter().map(|&adr| qvel[adr]));
    }

    fn joint_positions(&self) -> Vec<f64> {
        let qpos = self.data.qpos();
        self.qpos_adr.iter().map(|&adr| qpos[adr]).collect()
    }

    fn set_joint_targets(&mut self, targets: &[f64]) -> Result<(), SimError> {
        inputs::set_targets(&self.model, targets, &mut self.targets)?;
        self.data.ctrl_mut().copy_from_slice(&self.targets);
        Ok(())
    }

    fn set_joint_torque_offsets(&mut self, offsets: &[f64]) -> Result<(), SimError> {
        inputs::set_torque_offsets(&self.model, offsets, &mut self.torque_offsets)?;
        // Only the ranges and the applied forces change (torque noise sets them every physics step).
        // SAFETY: only values change; every size, index and address table of the model stays as built.
        let mj = unsafe { self.data.model_mut() };
        for ((range, joint), offset) in mj
            .actuator_forcerange_mut()
            .iter_mut()
            .zip(&self.model.joints)
            .zip(&self.torque_offsets)
        {
            let bound = (joint.effort - offset.abs()).max(0.0);
            *range = force_range(&self.config, bound);
        }
        let applied = self.data.qfrc_applied_mut();
        for (&adr, &offset) in self.dof_adr.iter().zip(&self.torque_offsets) {
            applied[adr] = offset;
        }
        Ok(())
    }

    fn joint_targets(&self) -> &[f64] {
        &self.targets
    }

    fn step(&mut self) {
        self.save_step_start();
        // `mj_step` in its two stages, the first skipped where it already ran for this state.
        if !self.first_stage_current {
            self.data.step1();
        }
        self.first_stage_current = false;
        self.ground_contacts_kept = false;
        loop {
            self.data.step2();
            self.update_torques();
            let mut over = false;
            for (j, joint) in self.model.joints.iter().enumerate() {
                let bound = (joint.effort - self.torque_offsets[j].abs()).max(0.0);
                let tau = self.torques[j] - self.torque_offsets[j];
                if self.held[j] == 0.0 && tau.abs() > bound {
                    self.held[j] = tau.signum();
                    over = true;
                }
            }
            if !over {
                break;
            }
            // Each retake holds at least one more actuator, so this ends.
            self.retaken_steps += 1;
            self.restore_step_start();
            self.write_ctrl();
            self.data.step1();
        }
        if self.held.iter().any(|&h| h != 0.0) {
            self.held.fill(0.0);
            self.write_ctrl();
        }
    }

    fn retaken_steps(&self) -> u64 {
        self.retaken_steps
    }

    fn applied_torques(&self) -> &[f64] {
        &self.torques
    }

    fn body_poses(&self) -> Vec<Pose> {
        let state = self.state();
        kinematics::body_poses(&self.model, &state.root, &state.q)
    }

    fn body_twists(&self) -> Vec<Twist> {
        let state = self.state();
        let poses = kinematics::body_poses(&self.model, &state.root, &state.q);
        kinematics::body_twists(&self.model, &poses, state.root_twist, &state.qd)
    }

    fn engine_body_frames_into(&mut self, poses: &mut Vec<Pose>, twists: &mut Vec<Twist>) -> bool {
        if !self.first_stage_current {
            // The first stage replaces the last step's contacts with the new state's.
            let mut kept = std::mem::take(&mut self.kept_ground_forces);
            self.ground_contact_forces(&mut kept);
            self.kept_ground_forces = kept;
            self.kept_non_foot_contacts = self.non_foot_ground_contacts();
            self.ground_contacts_kept = true;
            self.data.step1();
            self.first_stage_current = true;
        }
        self.write_mujoco_body_frames(poses, twists);
        true
    }

    fn ground_contact_forces(&self, out: &mut [DVec3]) {
        out.fill(DVec3::ZERO);
        if self.ground_contacts_kept {
            for (slot, kept) in out.iter_mut().zip(&self.kept_ground_forces) {
                *slot = *kept;
            }
            return;
        }
        let contacts = self.data.contact();
        self.for_each_ground_contact(|index, body| {
            let contact = &contacts[index];
            let local = self.data.contact_force(index);
            let f = &contact.frame;
            // The contact frame's rows are the normal (from geom 1 to geom 2) and two tangents; the force
            // is the one geom 1 exerts on geom 2.
            let world = DVec3::new(f[0], f[1], f[2]) * local[0]
                + DVec3::new(f[3], f[4], f[5]) * local[1]
                + DVec3::new(f[6], f[7], f[8]) * local[2];
            let on_robot = if contact.geom[0] as usize == self.ground_geom {
                world
            } else {
                -world
            };
            if let Some(slot) = out.get_mut(body) {
                *slot += on_robot;
            }
        });
    }

    fn non_foot_ground_contacts(&self) -> Vec<usize> {
        if self.ground_contacts_kept {
            return self.kept_non_foot_contacts.clone();
        }
        let mut touching = Vec::new();
        self.for_each_ground_contact(|_, body| {
            if !self.model.feet.contains(&body) && !touching.contains(&body) {
                touching.push(body);
            }
        });
        touching.sort_unstable();
        touching
    }

    fn set_root_horizontal_velocity(&mut self, v: DVec3) -> Result<(), SimError> {
        inputs::check_push(v)?;
        let qvel = self.data.qvel_mut();
        qvel[0] = v.x;
        qvel[1] = v.y;
        self.first_stage_current = false;
        Ok(())
    }

    fn apply_root_push(&mut self, dv: DVec3) -> Result<(), SimError> {
        inputs::check_push(dv)?;
        let qvel = self.data.qvel_mut();
        qvel[0] += dv.x;
        qvel[1] += dv.y;
        qvel[2] += dv.z;
        self.first_stage_current = false;
        Ok(())
    }
}

/// The actuator's force range: the bound itself under the explicit PD, none under the implicit actuators
/// (whose bound [`MujocoSim`] applies to the implicit law by retaking the step).
fn force_range(config: &SimConfig, bound: f64) -> [f64; 2] {
    match config.actuator {
        Actuator::ExplicitPd => [-bound, bound],
        Actuator::ImplicitSpring | Actuator::ImplicitMotor => [-UNBOUNDED, UNBOUNDED],
    }
}

/// A force range no actuator reaches.
const UNBOUNDED: f64 = 1e12;

/// MuJoCo's warnings and errors go to the process's log (`tracing`, target `mujoco`) instead of stdout
/// and a `MUJOCO_LOG.TXT` in the working directory, MuJoCo's default.
fn route_mujoco_messages() {
    static ROUTED: std::sync::Once = std::sync::Once::new();
    // SAFETY: `Once` runs this before any simulator of this process exists, and blocks every other
    // thread that builds one until it is done, so no thread uses MuJoCo meanwhile.
    ROUTED.call_once(|| unsafe { mujoco_rs::logging::set_log_handler(forward_message) });
}

/// Warnings and errors at their level; MuJoCo's information (the compile time of every model it loads,
/// one per environment) as debug output.
fn forward_message(message: &MjLogMessage) {
    match message.level() {
        MjtLogLevel::mjLOG_DEBUG | MjtLogLevel::mjLOG_INFO => {
            tracing::debug!(target: "mujoco", "{}", message.subject())
        }
        MjtLogLevel::mjLOG_WARNING => tracing::warn!(target: "mujoco", "{}", message.subject()),
        MjtLogLevel::mjLOG_ERROR => tracing::error!(target: "mujoco", "{}", message.subject()),
    }
}
