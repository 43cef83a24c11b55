//! The simulated H1 stands on fixed targets at its spawn height, its feet carry its weight, and lying on
//! the ground is reported as non-foot contact.

use hover_actor::sim::{PhysicsParams, SimConfig, Simulator};
use hover_core::kinematics;
use hover_core::math::{DQuat, DVec3, Pose};
use hover_core::robot::{RobotModel, Shape};
use hover_core::state::RobotState;

use crate::sim_support::{build, engines};

fn tilt(rotation: DQuat) -> f64 {
    (rotation * DVec3::Z).dot(DVec3::Z).clamp(-1.0, 1.0).acos()
}

#[test]
fn spawn_height_puts_the_lowest_foot_point_on_the_ground() {
    let model = RobotModel::h1();
    let state = RobotState::default_standing(&model);
    let poses = kinematics::body_poses(&model, &state.root, &state.q);
    let mut lowest = f64::INFINITY;
    for &foot in &model.feet {
        for collision in &model.bodies[foot].collisions {
            let Shape::Box { half_extents: h } = collision.shape else {
                continue;
            };
            let frame = poses[foot].compose(&collision.origin);
            for corner in 0..8 {
                let sign = |bit: usize| if corner & (1 << bit) == 0 { -1.0 } else { 1.0 };
                let local = DVec3::new(sign(0) * h.x, sign(1) * h.y, sign(2) * h.z);
                lowest = lowest.min(frame.transform_point(local).z);
            }
        }
    }
    assert!(lowest.abs() < 1e-3, "lowest foot corner at {lowest} m");
}

#[test]
fn stands_ten_seconds_on_fixed_default_targets() {
    for engine in engines("stands_ten_seconds_on_fixed_default_targets") {
        stands_ten_seconds(build(
            engine,
            &RobotModel::h1(),
            &SimConfig::default(),
            &PhysicsParams::fixed_target_standing(&RobotModel::h1()),
        ));
    }
}

fn stands_ten_seconds(mut sim: Box<dyn Simulator>) {
    let model = sim.model().clone();
    let config = sim.config().clone();
    let engine = config.engine;
    let start = sim.state().root.translation.z;
    let targets = model.default_q();
    let steps = (10.0 / config.control_dt()).round() as usize;
    let (mut worst_height, mut worst_tilt) = (0.0f64, 0.0f64);
    let mut vertical_force = 0.0;
    for _ in 0..steps {
        sim.step_control(&targets).unwrap();
        let root = sim.state().root;
        worst_height = worst_height.max((root.translation.z - start).abs());
        worst_tilt = worst_tilt.max(tilt(root.rotation));
        vertical_force += sim.foot_contact_forces().iter().map(|f| f.z).sum::<f64>() / steps as f64;
        assert!(!sim.non_foot_ground_contact(), "only the feet touch the ground");
    }
    let weight = model.total_mass() * config.gravity;
    eprintln!(
        "{engine}: spawn {start:.4} m, worst height change {worst_height:.4} m, worst tilt {:.3}°, mean foot force {vertical_force:.1} N (weight {weight:.1} N)",
        worst_tilt.to_degrees()
    );
    assert!(worst_height < 0.02, "{engine}: pelvis height moved {worst_height} m");
    assert!(
        worst_tilt < 5f64.to_radians(),
        "{engine}: pelvis tilted {}°",
        worst_tilt.to_degrees()
    );
    assert!(
        (vertical_force - weight).abs() < 0.02 * weight,
        "{engine}: the feet carry {vertical_force} N of {weight} N"
    );
}

#[test]
fn lying_on_the_ground_is_non_foot_contact() {
    for engine in engines("lying_on_the_ground_is_non_foot_contact") {
        lying_on_the_ground(engine);
    }
}

fn lying_on_the_ground(engine: hover_actor::sim::Engine) {
    let model = RobotModel::h1();
    let mut sim = build(engine, &model, &SimConfig::default(), &PhysicsParams::nominal(&model));
    let mut state = RobotState::default_standing(&model);
    // On its back, the pelvis 12 cm above the ground.
    state.root = Pose::new(
        DVec3::new(0.0, 0.0, 0.12),
        DQuat::from_rotation_y(-std::f64::consts::FRAC_PI_2),
    );
    sim.reset(&state).unwrap();
    for _ in 0..25 {
        sim.step_control(&model.default_q()).unwrap();
    }
    let touching = sim.non_foot_ground_contacts();
    assert!(sim.non_foot_ground_contact());
    assert!(
        !touching.is_empty() && touching.iter().all(|b| !model.feet.contains(b)),
        "{engine}: {touching:?}"
    );
}

/// Linear momentum of the robot from the simulator's body twists and the model's centres of mass.
fn momentum(model: &RobotModel, sim: &dyn Simulator) -> DVec3 {
    let poses = sim.body_poses();
    let twists = sim.body_twists();
    model
        .bodies
        .iter()
        .enumerate()
        .map(|(b, body)| {
            let arm = poses[b].rotation * body.inertial.center_of_mass;
            (twists[b].linear + twists[b].angular.cross(arm)) * body.inertial.mass
        })
        .sum()
}

#[test]
fn foot_forces_equal_the_momentum_change_of_the_robot() {
    for engine in engines("foot_forces_equal_the_momentum_change_of_the_robot") {
        foot_forces_equal_the_momentum_change(engine);
    }
}

fn foot_forces_equal_the_momentum_change(engine: hover_actor::sim::Engine) {
    let model = RobotModel::h1();
    let config = SimConfig {
        engine,
        ..SimConfig::default()
    };
    let mut sim = build(engine, &model, &config, &PhysicsParams::nominal(&model));
    // Landing while sliding diagonally, so that friction acts along both horizontal axes.
    let mut state = RobotState::default_standing(&model);
    state.root_twist.linear = DVec3::new(0.7, -0.4, 0.0);
    sim.reset(&state).unwrap();
    let gravity = DVec3::new(0.0, 0.0, -config.gravity) * model.total_mass();
    let mut worst = 0.0f64;
    for _ in 0..60 {
        let before = momentum(&model, sim.as_ref());
        sim.step();
        let external = (momentum(&model, sim.as_ref()) - before) / config.dt - gravity;
        let feet: DVec3 = sim.foot_contact_forces().iter().sum();
        let error = (external - feet).length() / external.length().max(50.0);
        worst = worst.max(error);
        assert!(error < 0.05, "{engine}: {external} vs {feet}");
    }
    eprintln!("{engine}: worst relative mismatch {worst:.4}");
}
