//! The engines a simulator contract runs on: rapier always, MuJoCo where this build has it (the
//! `mujoco` feature, which `scripts/test.sh` turns on); a build without it says so.

use hover_actor::sim::{simulator, Engine, PhysicsParams, SimConfig, Simulator};
use hover_core::robot::RobotModel;
use hover_core::skipped_tests::report_skip;

/// The engines to run `test` on; reports the skip of the MuJoCo run where this build lacks it.
pub fn engines(test: &str) -> Vec<Engine> {
    let mut engines = vec![Engine::Rapier];
    if Engine::Mujoco.is_available() {
        engines.push(Engine::Mujoco);
    } else {
        report_skip(
            &format!("{test} [mujoco]"),
            "built without the `mujoco` feature (scripts/test.sh turns it on)",
        );
    }
    engines
}

/// A simulator of `engine` with the rest of `config`.
pub fn build(engine: Engine, model: &RobotModel, config: &SimConfig, params: &PhysicsParams) -> Box<dyn Simulator> {
    let config = SimConfig {
        engine,
        ..config.clone()
    };
    simulator(model, &config, params).unwrap_or_else(|e| panic!("{engine}: {e}"))
}

/// Fixed-target standing needs stiffer legs than the RL gains (a policy supplies the balance there):
/// hips and knees ×5, damping ×3. The ankles need far more: their RL stiffness (20 N·m/rad) is a small
/// fraction of the m·g·h ≈ 450 N·m/rad that holds a rigid inverted pendulum over the feet, and at ×15
/// the robot leans onto its toes and falls within 3 s; ×40 (800 N·m/rad, still clamped to 40 N·m) holds.
pub fn standing_params(model: &RobotModel) -> PhysicsParams {
    let mut params = PhysicsParams::nominal(model);
    for (j, joint) in model.joints.iter().enumerate() {
        if joint.lower_body {
            params.stiffness_scales[j] = if joint.name.contains("ankle") { 40.0 } else { 5.0 };
            params.damping_scales[j] = 3.0;
        }
    }
    params
}
