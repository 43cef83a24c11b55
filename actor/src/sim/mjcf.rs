//! The robot model as MuJoCo's MJCF, for the MuJoCo engine: the same bodies and frames, inertials,
//! hinge axes and limits, collision primitives and friction as the rapier world, and one position
//! actuator per joint realising the project's PD law.
//!
//! MuJoCo's own URDF loader cannot serve: it does not read `<capsule>`, and it would fold the links
//! differently. The generator works from [`RobotModel`], whose bodies already have fixed joints folded in,
//! so body `i` of the model is the MJCF body of the same name and its frame is the model's body frame.

use std::fmt::Write;

use hover_core::math::{DQuat, DVec3, Pose};
use hover_core::robot::{RobotModel, Shape};

use super::config::{Actuator, PhysicsParams, SimConfig};
use super::SimError;

/// Name of the ground plane's geom.
pub const GROUND: &str = "ground";

/// The joint limits' constraint: MuJoCo's stiffest stable time constant at dt = 5 ms (2·dt), a hard
/// impedance, and a 0.02 rad margin so that the constraint acts before the joint reaches its limit.
/// MuJoCo's defaults (0.02 s, impedance 0.9–0.95, no margin) let a hip roll driven 0.5 rad past its
/// limit overshoot by 0.17 rad; with these the worst is 0.077 rad (rapier's stop: 0.13).
const LIMIT: &str = r#"solreflimit="0.01 1" solimplimit="0.95 0.99 0.001" margin="0.02""#;

/// The actuator's damping term. Under the implicit actuators it is `kd + kp·dt`: MuJoCo's
/// `implicitfast` integrator treats the actuator's velocity derivative implicitly, which makes the
/// applied torque `kp·(q* − q) − (kd + kp·dt)·q̇⁺`, the backward-Euler PD rapier's spring solves. Under the
/// explicit PD it is `kd`, integrated explicitly (`Euler`).
pub fn actuator_damping(config: &SimConfig, stiffness: f64, damping: f64) -> f64 {
    match config.actuator {
        Actuator::ExplicitPd => damping,
        Actuator::ImplicitSpring | Actuator::ImplicitMotor => damping + stiffness * config.dt,
    }
}

/// MuJoCo's integrator for `config.actuator`.
pub fn integrator(config: &SimConfig) -> &'static str {
    match config.actuator {
        Actuator::ExplicitPd => "Euler",
        Actuator::ImplicitSpring | Actuator::ImplicitMotor => "implicitfast",
    }
}

/// The MJCF document of `model` under `config` and `params`.
pub fn mjcf(model: &RobotModel, config: &SimConfig, params: &PhysicsParams) -> Result<String, SimError> {
    config.validate_fields()?;
    params.validate(model)?;
    if model.bodies.is_empty() || model.bodies[0].parent.is_some() {
        return Err(SimError::Model("body 0 must be the floating root".into()));
    }
    let torso = model.body_index(&config.torso_body).ok_or_else(|| SimError::Config {
        field: "torso_body",
        message: format!("'{}' is not a body of robot '{}'", config.torso_body, model.name),
    })?;
    let mut children = vec![Vec::new(); model.bodies.len()];
    for (index, body) in model.bodies.iter().enumerate().skip(1) {
        let parent = body
            .parent
            .filter(|&p| p < index)
            .ok_or_else(|| SimError::Model(format!("body '{}' must come after its parent", body.name)))?;
        children[parent].push(index);
    }

    let friction = format!("{} 0.005 0.0001", params.friction);
    let (contype, conaffinity) = if config.self_collision { (1, 1) } else { (0, 1) };
    let mut xml = String::new();
    let _ = writeln!(xml, r#"<mujoco model="{}">"#, escape(&model.name));
    let _ = writeln!(
        xml,
        r#"  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>"#
    );
    let _ = writeln!(
        xml,
        r#"  <option timestep="{}" gravity="0 0 {}" integrator="{}"/>"#,
        config.dt,
        -config.gravity,
        integrator(config)
    );
    let _ = writeln!(xml, "  <worldbody>");
    let _ = writeln!(
        xml,
        r#"    <geom name="{GROUND}" type="plane" size="0 0 1" contype="1" conaffinity="1" friction="{friction}"/>"#
    );
    let mut emitter = Emitter {
        model,
        params,
        torso,
        children: &children,
        geom: format!(r#"contype="{contype}" conaffinity="{conaffinity}" friction="{friction}""#),
        xml,
    };
    emitter.body(0, 2)?;
    let mut xml = emitter.xml;
    let _ = writeln!(xml, "  </worldbody>");
    let _ = writeln!(xml, "  <actuator>");
    for (j, joint) in model.joints.iter().enumerate() {
        let kp = joint.stiffness * params.stiffness_scales[j];
        let kd = joint.damping * params.damping_scales[j];
        let kv = actuator_damping(config, kp, kd);
        let _ = writeln!(
            xml,
            r#"    <position name="{name}" joint="{name}" kp="{kp}" kv="{kv}" forcerange="{lo} {hi}"/>"#,
            name = escape(&joint.name),
            lo = -joint.effort,
            hi = joint.effort,
        );
    }
    let _ = writeln!(xml, "  </actuator>");
    let _ = writeln!(xml, "</mujoco>");
    Ok(xml)
}

struct Emitter<'a> {
    model: &'a RobotModel,
    params: &'a PhysicsParams,
    torso: usize,
    children: &'a [Vec<usize>],
    geom: String,
    xml: String,
}

impl Emitter<'_> {
    fn body(&mut self, index: usize, depth: usize) -> Result<(), SimError> {
        let body = &self.model.bodies[index];
        let pad = "  ".repeat(depth);
        let origin = if index == 0 {
            Pose::from_translation(DVec3::new(0.0, 0.0, self.model.spawn_height))
        } else {
            body.origin
        };
        let _ = writeln!(
            self.xml,
            r#"{pad}<body name="{}" {}>"#,
            escape(&body.name),
            frame(&origin)
        );
        if index == 0 {
            let _ = writeln!(self.xml, r#"{pad}  <freejoint name="root"/>"#);
        } else {
            let j = body
                .joint
                .ok_or_else(|| SimError::Model(format!("body '{}' hangs from no actuated joint", body.name)))?;
            let joint = &self.model.joints[j];
            let axis = joint.axis.normalize();
            let _ = writeln!(
                self.xml,
                r#"{pad}  <joint name="{}" type="hinge" axis="{} {} {}" range="{} {}" damping="0" armature="0" {LIMIT}/>"#,
                escape(&joint.name),
                axis.x,
                axis.y,
                axis.z,
                joint.lower,
                joint.upper
            );
        }
        let inertial = &body.inertial;
        if !(inertial.mass.is_finite() && inertial.mass > 0.0) {
            return Err(SimError::Model(format!("body '{}' has no mass", body.name)));
        }
        let scale = self.params.mass_scales[index];
        let com = inertial.center_of_mass
            + if index == self.torso {
                self.params.torso_com_offset
            } else {
                DVec3::ZERO
            };
        let i = inertial.inertia * scale;
        let _ = writeln!(
            self.xml,
            r#"{pad}  <inertial pos="{} {} {}" mass="{}" fullinertia="{} {} {} {} {} {}"/>"#,
            com.x,
            com.y,
            com.z,
            inertial.mass * scale,
            i.x_axis.x,
            i.y_axis.y,
            i.z_axis.z,
            i.y_axis.x,
            i.z_axis.x,
            i.z_axis.y
        );
        for collision in &body.collisions {
            let (kind, size) = match collision.shape {
                Shape::Box { half_extents: h } => ("box", format!("{} {} {}", h.x, h.y, h.z)),
                Shape::Capsule { radius, half_length } => ("capsule", format!("{radius} {half_length}")),
                Shape::Cylinder { radius, half_length } => ("cylinder", format!("{radius} {half_length}")),
                Shape::Sphere { radius } => ("sphere", format!("{radius}")),
            };
            let _ = writeln!(
                self.xml,
                r#"{pad}  <geom type="{kind}" size="{size}" {} {}/>"#,
                frame(&collision.origin),
                self.geom
            );
        }
        for &child in &self.children[index] {
            self.body(child, depth + 1)?;
        }
        let _ = writeln!(self.xml, "{pad}</body>");
        Ok(())
    }
}

/// MJCF `pos` and `quat` (w first) attributes of a pose.
fn frame(pose: &Pose) -> String {
    let t = pose.translation;
    let q: DQuat = pose.rotation.normalize();
    format!(
        r#"pos="{} {} {}" quat="{} {} {} {}""#,
        t.x, t.y, t.z, q.w, q.x, q.y, q.z
    )
}

fn escape(name: &str) -> String {
    name.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_body_joint_geom_and_actuator_of_the_model_is_in_the_document() {
        let model = RobotModel::h1();
        let xml = mjcf(&model, &SimConfig::default(), &PhysicsParams::nominal(&model)).unwrap();
        assert_eq!(xml.matches("<body ").count(), model.bodies.len());
        assert_eq!(xml.matches(r#"type="hinge""#).count(), model.num_joints());
        assert_eq!(xml.matches("<position ").count(), model.num_joints());
        let geoms: usize = model.bodies.iter().map(|b| b.collisions.len()).sum();
        assert_eq!(xml.matches("<geom ").count(), geoms + 1);
        for body in &model.bodies {
            assert!(xml.contains(&format!(r#"<body name="{}""#, body.name)), "{}", body.name);
        }
    }

    #[test]
    fn the_implicit_actuators_damp_by_kd_plus_kp_dt_and_the_explicit_by_kd() {
        let config = SimConfig::default();
        assert_eq!(actuator_damping(&config, 200.0, 5.0), 5.0 + 200.0 * config.dt);
        assert_eq!(integrator(&config), "implicitfast");
        let explicit = SimConfig {
            actuator: Actuator::ExplicitPd,
            ..SimConfig::default()
        };
        assert_eq!(actuator_damping(&explicit, 200.0, 5.0), 5.0);
        assert_eq!(integrator(&explicit), "Euler");
    }

    #[test]
    fn a_body_listed_before_its_parent_is_refused_with_its_name() {
        let mut model = RobotModel::h1();
        model.bodies[1].parent = Some(5);
        let err = mjcf(&model, &SimConfig::default(), &PhysicsParams::nominal(&model)).unwrap_err();
        assert!(err.to_string().contains("must come after its parent"), "{err}");
    }
}
