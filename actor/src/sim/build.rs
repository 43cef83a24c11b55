//! Building the rapier world of one environment from the robot model: ground, link bodies with the
//! model's mass properties and collision primitives, and the multibody of revolute joints.

use hover_core::math::{DMat3, DQuat, DVec3, Pose};
use hover_core::robot::{Body, RobotModel, Shape};
use rapier3d::prelude::*;

use super::config::{PhysicsParams, SimConfig};
use super::convert;
use super::SimError;

/// Collision group of the ground.
pub const GROUND_GROUP: Group = Group::GROUP_1;
/// Collision group of the robot's bodies.
pub const ROBOT_GROUP: Group = Group::GROUP_2;

/// The handles of a built world.
pub struct BuiltWorld {
    pub world: PhysicsWorld,
    pub ground: ColliderHandle,
    /// Rigid body of each model body.
    pub bodies: Vec<RigidBodyHandle>,
    pub multibody: MultibodyIndex,
    /// Multibody link id of each model body.
    pub links: Vec<usize>,
    /// Index in the generalised velocity of each joint's degree of freedom (model joint order).
    pub dofs: Vec<usize>,
    /// The colliders of each model body.
    pub body_colliders: Vec<Vec<ColliderHandle>>,
    /// How far (m) each model body's colliders reach from its origin: the radius of the sphere about
    /// the origin that holds them.
    pub body_reach: Vec<Real>,
}

/// The collision groups of a robot collider: with the ground or not, and with the other bodies where
/// self-collision is on.
pub fn robot_groups(config: &SimConfig, with_ground: bool) -> InteractionGroups {
    let mut filter = Group::NONE;
    if with_ground {
        filter |= GROUND_GROUP;
    }
    if config.self_collision {
        filter |= ROBOT_GROUP;
    }
    InteractionGroups::new(ROBOT_GROUP, filter, InteractionTestMode::And)
}

/// Whether a robot collider of `groups` ([`robot_groups`]) is paired with the ground.
pub fn touches_ground(groups: InteractionGroups) -> bool {
    groups.filter.intersects(GROUND_GROUP)
}

/// Rapier's integration parameters for `config`.
pub fn integration_parameters(config: &SimConfig) -> IntegrationParameters {
    let contact = SpringCoefficients::new(
        config.contact_natural_frequency as Real,
        config.contact_damping_ratio as Real,
    );
    IntegrationParameters {
        dt: config.dt as Real,
        num_solver_iterations: config.solver_iterations,
        num_internal_pgs_iterations: config.pgs_iterations,
        num_internal_stabilization_iterations: config.stabilization_iterations,
        contact_softness: contact,
        static_contact_softness: contact,
        max_ccd_substeps: usize::from(config.ccd),
        ..IntegrationParameters::default()
    }
}

pub fn build_world(model: &RobotModel, config: &SimConfig, params: &PhysicsParams) -> Result<BuiltWorld, SimError> {
    if model.bodies.is_empty() || model.bodies[0].parent.is_some() {
        return Err(SimError::Model("body 0 must be the floating root".into()));
    }
    let mut world = PhysicsWorld::new();
    world.gravity = Vector::new(0.0, 0.0, -config.gravity as Real);
    world.integration_parameters = integration_parameters(config);

    let ground = world.insert_collider(
        ColliderBuilder::new(SharedShape::halfspace(Vector::Z))
            .friction(params.friction as Real)
            .collision_groups(InteractionGroups::new(
                GROUND_GROUP,
                Group::ALL,
                InteractionTestMode::And,
            ))
            .build(),
        None,
    );

    let torso = torso_index(model, config)?;
    let mut bodies = Vec::with_capacity(model.bodies.len());
    let (mut body_colliders, mut body_reach) = (Vec::new(), Vec::new());
    for (index, body) in model.bodies.iter().enumerate() {
        let mprops = mass_properties(body, params.mass_scales[index], com_offset(index, torso, params))?;
        let rb = RigidBodyBuilder::dynamic()
            .can_sleep(false)
            .additional_mass_properties(mprops)
            .build();
        let handle = world.insert_body(rb);
        let mut colliders = Vec::with_capacity(body.collisions.len());
        let mut reach: Real = 0.0;
        for collision in &body.collisions {
            let collider = ColliderBuilder::new(shape(&collision.shape))
                .position(convert::pose(&shape_frame(&collision.shape, &collision.origin)))
                .density(0.0)
                .friction(params.friction as Real)
                .collision_groups(robot_groups(config, true))
                .user_data(index as u128)
                .build();
            let sphere = collider.shape().compute_bounding_sphere(
                collider
                    .position_wrt_parent()
                    .unwrap_or(&rapier3d::math::Pose::IDENTITY),
            );
            reach = reach.max(sphere.center.length() + sphere.radius);
            colliders.push(world.insert_collider(collider, Some(handle)));
        }
        bodies.push(handle);
        body_colliders.push(colliders);
        body_reach.push(reach);
    }

    for (index, body) in model.bodies.iter().enumerate().skip(1) {
        let parent = body
            .parent
            .ok_or_else(|| SimError::Model(format!("body '{}' has no parent", body.name)))?;
        let joint = revolute_joint(model, body)?;
        world
            .multibody_joints
            .insert(bodies[parent], bodies[index], joint, true)
            .ok_or_else(|| SimError::Model(format!("rapier refused the joint of body '{}'", body.name)))?;
    }

    let link_of = |handle: RigidBodyHandle| {
        world
            .multibody_joints
            .rigid_body_link(handle)
            .copied()
            .ok_or_else(|| SimError::Model("a body is not part of the multibody".into()))
    };
    let root_link = link_of(bodies[0])?;
    let mut links = Vec::with_capacity(bodies.len());
    for &handle in &bodies {
        let link = link_of(handle)?;
        if link.multibody != root_link.multibody {
            return Err(SimError::Model("the bodies do not form one tree".into()));
        }
        links.push(link.id);
    }
    let multibody = root_link.multibody;
    let mb = world
        .multibody_joints
        .get_multibody_mut(multibody)
        .ok_or_else(|| SimError::Model("the multibody vanished".into()))?;
    mb.set_self_contacts_enabled(config.self_collision);
    let dofs = model
        .joints
        .iter()
        .map(|j| mb.link(links[j.body]).map(|l| l.assembly_id()))
        .collect::<Option<Vec<_>>>()
        .ok_or_else(|| SimError::Model("a joint's link is missing".into()))?;

    Ok(BuiltWorld {
        world,
        ground,
        bodies,
        multibody,
        links,
        dofs,
        body_colliders,
        body_reach,
    })
}

fn torso_index(model: &RobotModel, config: &SimConfig) -> Result<usize, SimError> {
    model.body_index(&config.torso_body).ok_or_else(|| SimError::Config {
        field: "torso_body",
        message: format!("'{}' is not a body of robot '{}'", config.torso_body, model.name),
    })
}

pub fn com_offset(body: usize, torso: usize, params: &PhysicsParams) -> DVec3 {
    if body == torso {
        params.torso_com_offset
    } else {
        DVec3::ZERO
    }
}

/// The body's mass properties with its mass (and inertia) scaled and its centre of mass shifted.
pub fn mass_properties(body: &Body, mass_scale: f64, com_offset: DVec3) -> Result<MassProperties, SimError> {
    let inertial = &body.inertial;
    if inertial.mass.is_nan() || inertial.mass <= 0.0 {
        return Err(SimError::Model(format!("body '{}' has no mass", body.name)));
    }
    let inertia: DMat3 = inertial.inertia * mass_scale;
    let m = Matrix::from_cols_array(&inertia.to_cols_array().map(|v| v as Real));
    Ok(MassProperties::with_inertia_matrix(
        convert::vector(inertial.center_of_mass + com_offset),
        (inertial.mass * mass_scale) as Real,
        m,
    ))
}

/// Parry's cylinder runs along its local y axis; the model's along z.
fn shape_frame(shape: &Shape, origin: &Pose) -> Pose {
    match shape {
        Shape::Cylinder { .. } => origin.compose(&Pose::new(
            DVec3::ZERO,
            DQuat::from_rotation_x(std::f64::consts::FRAC_PI_2),
        )),
        _ => *origin,
    }
}

fn shape(shape: &Shape) -> SharedShape {
    match *shape {
        Shape::Box { half_extents: h } => SharedShape::cuboid(h.x as Real, h.y as Real, h.z as Real),
        Shape::Capsule { radius, half_length } => SharedShape::capsule_z(half_length as Real, radius as Real),
        Shape::Cylinder { radius, half_length } => SharedShape::cylinder(half_length as Real, radius as Real),
        Shape::Sphere { radius } => SharedShape::ball(radius as Real),
    }
}

/// A revolute multibody joint whose free axis (rapier's local x) is the model joint's axis, with the
/// model's limits and a force-based motor bounded by the effort limit. Parent and child never collide.
fn revolute_joint(model: &RobotModel, body: &Body) -> Result<GenericJoint, SimError> {
    let index = body
        .joint
        .ok_or_else(|| SimError::Model(format!("body '{}' hangs from no actuated joint", body.name)))?;
    let joint = &model.joints[index];
    let axis_frame = Pose::new(DVec3::ZERO, DQuat::from_rotation_arc(DVec3::X, joint.axis.normalize()));
    Ok(GenericJointBuilder::new(JointAxesMask::LOCKED_REVOLUTE_AXES)
        .local_frame1(convert::pose(&body.origin.compose(&axis_frame)))
        .local_frame2(convert::pose(&axis_frame))
        .limits(JointAxis::AngX, [joint.lower as Real, joint.upper as Real])
        .motor_model(JointAxis::AngX, MotorModel::ForceBased)
        .motor_position(
            JointAxis::AngX,
            joint.default_position as Real,
            joint.stiffness as Real,
            joint.damping as Real,
        )
        .motor_max_force(JointAxis::AngX, joint.effort as Real)
        .contacts_enabled(false)
        .build())
}
