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
