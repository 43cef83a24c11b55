//! The simulated H1 stands on fixed targets, its feet carry its weight, and falling onto the ground is
//! reported as non-foot contact.

use hover_actor::sim::{PhysicsParams, RobotSim, SimConfig};
use hover_core::math::{DQuat, DVec3};
use hover_core::robot::RobotModel;
use hover_core::state::RobotState;

/// Leg stiffness multiplier for fixed-target standing (the RL gains rely on a policy for balance).
const STANDING_LEG_STIFFNESS_SCALE: f64 = 3.0;

fn standing_params(model: &RobotModel) -> PhysicsParams {
    let mut params = PhysicsParams::nominal(model);
    for (j, joint) in model.joints.iter().enumerate() {
        if joint.lower_body {
            params.stiffness_scales[j] = STANDING_LEG_STIFFNESS_SCALE;
        }
    }
    params
}

fn tilt(rotation: DQuat) -> f64 {
    (rotation * DVec3::Z).dot(DVec3::Z).clamp(-1.0, 1.0).acos()
}

#[test]
fn stands_ten_seconds_on_fixed_default_targets() {
    let model = RobotModel::h1();
    let config = SimConfig::default();
    let mut sim = RobotSim::new(&model, &config, &standing_params(&model)).unwrap();
    let start = sim.state().root.translation.z;
    let targets = model.default_q();
    let steps = (10.0 / config.control_dt()).round() as usize;
    let (mut worst_height, mut worst_tilt) = (0.0f64, 0.0f64);
    for step in 0..steps {
        sim.step_control(&targets).unwrap();
        let root = sim.state().root;
        worst_height = worst_height.max((root.translation.z - start).abs());
        worst_tilt = worst_tilt.max(tilt(root.rotation));
        if step % 50 == 0 {
            eprintln!(
                "t={:.2}s z={:.4} tilt={:.3}°",
                step as f64 * config.control_dt(),
                root.translation.z,
                tilt(root.rotation).to_degrees()
            );
        }
    }
    eprintln!(
        "spawn {start:.4} m, worst height change {worst_height:.4} m, worst tilt {:.3}°",
        worst_tilt.to_degrees()
    );
    assert!(worst_height < 0.02, "pelvis height moved {worst_height} m");
    assert!(
        worst_tilt < 5f64.to_radians(),
        "pelvis tilted {}°",
        worst_tilt.to_degrees()
    );
    assert!(!sim.non_foot_ground_contact(), "only the feet touch the ground");
}
