//! Actuation contracts: torques stay within the effort limits and joints within their limits, whatever the
//! targets, for both actuator models.

use hover_actor::sim::{Actuator, Engine, PhysicsParams, SimConfig, Simulator};
use hover_core::robot::RobotModel;
use hover_core::state::RobotState;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::sim_support::{build, engines};

/// Random targets up to 0.5 rad beyond each joint's limits, held for 0.2 s each, for 4 s, robot hanging
/// 0.3 m above the ground and falling onto it.
fn drive_beyond_limits(engine: Engine, actuator: Actuator, check: impl FnMut(&RobotModel, &dyn Simulator)) {
    drive_beyond_limits_with_noise(engine, actuator, 0.0, check)
}

/// As [`drive_beyond_limits`], with torque offsets drawn up to `noise · effort` at each control step.
fn drive_beyond_limits_with_noise(
    engine: Engine,
    actuator: Actuator,
    noise: f64,
    mut check: impl FnMut(&RobotModel, &dyn Simulator),
) {
    let model = RobotModel::h1();
    let config = SimConfig {
        actuator,
        ..SimConfig::default()
    };
    let mut sim = build(engine, &model, &config, &PhysicsParams::nominal(&model));
    let mut state = RobotState::default_standing(&model);
    state.root.translation.z += 0.3;
    sim.reset(&state).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for _ in 0..20 {
        let targets: Vec<f64> = model
            .joints
            .iter()
            .map(|j| rng.random_range(j.lower - 0.5..j.upper + 0.5))
            .collect();
        for _ in 0..10 {
            sim.set_joint_targets(&targets).unwrap();
            if noise > 0.0 {
                let offsets: Vec<f64> = model
                    .joints
                    .iter()
                    .map(|j| rng.random_range(-noise..noise) * j.effort)
                    .collect();
                sim.set_joint_torque_offsets(&offsets).unwrap();
            }
            for _ in 0..config.decimation {
                sim.step();
                check(&model, sim.as_ref());
            }
        }
    }
}

fn torques_within_effort(test: &str, actuators: &[Actuator], noise: f64) {
    for engine in engines(test) {
        for &actuator in actuators {
            torques_within_effort_on(engine, actuator, noise);
        }
    }
}

fn torques_within_effort_on(engine: Engine, actuator: Actuator, noise: f64) {
    let (mut saturated, mut retaken) = (0, 0);
    drive_beyond_limits_with_noise(engine, actuator, noise, |model, sim| {
        retaken = sim.retaken_steps();
        for (tau, joint) in sim.applied_torques().iter().zip(&model.joints) {
            assert!(
                tau.is_finite() && tau.abs() <= joint.effort,
                "{engine} {actuator:?}: {}: {tau} N·m",
                joint.name
            );
            saturated += (tau.abs() == joint.effort) as usize;
        }
    });
    // The drive is hard enough to reach the limits: otherwise this test would prove nothing.
    assert!(
        saturated > 100,
        "{engine} {actuator:?}: only {saturated} saturated samples"
    );
    // And, for the springs, hard enough that impacts push some past their effort (those steps are taken
    // again on the motor row): the bound above holds because of the retake, not by luck.
    if actuator == Actuator::ImplicitSpring {
        assert!(retaken > 0, "{engine}: no step was retaken");
    }
}

#[test]
fn applied_torques_never_exceed_effort_limits_implicit_spring() {
    torques_within_effort(
        "applied_torques_never_exceed_effort_limits_implicit_spring",
        &[Actuator::ImplicitSpring],
        0.0,
    );
}

#[test]
fn applied_torques_never_exceed_effort_limits_implicit_motor() {
    torques_within_effort(
        "applied_torques_never_exceed_effort_limits_implicit_motor",
        &[Actuator::ImplicitMotor],
        0.0,
    );
}

#[test]
fn applied_torques_never_exceed_effort_limits_with_torque_noise() {
    torques_within_effort(
        "applied_torques_never_exceed_effort_limits_with_torque_noise",
        &[Actuator::ImplicitSpring, Actuator::ImplicitMotor, Actuator::ExplicitPd],
        0.5,
    );
}

#[test]
fn a_torque_offset_drives_a_joint_without_gains() {
    for engine in engines("a_torque_offset_drives_a_joint_without_gains") {
        a_torque_offset_drives_a_joint_without_gains_on(engine);
    }
}

fn a_torque_offset_drives_a_joint_without_gains_on(engine: Engine) {
    let model = RobotModel::h1();
    let config = SimConfig {
        gravity: 0.0,
        ..SimConfig::default()
    };
    let mut params = PhysicsParams::nominal(&model);
    params.stiffness_scales.fill(0.0);
    params.damping_scales.fill(0.0);
    let mut sim = build(engine, &model, &config, &params);
    let elbow = model.joint_index("left_elbow").unwrap();
    let mut offsets = vec![0.0; model.num_joints()];
    offsets[elbow] = 2.0;
    sim.set_joint_torque_offsets(&offsets).unwrap();
    for _ in 0..10 {
        sim.step();
        assert_eq!(sim.applied_torques()[elbow], 2.0, "{engine}");
    }
    let qd = sim.state().qd[elbow];
    assert!(qd > 0.5, "{engine}: the elbow turns with the offset: {qd} rad/s");
    offsets[elbow] = 0.0;
    sim.set_joint_torque_offsets(&offsets).unwrap();
    let before = sim.state().qd[elbow];
    for _ in 0..10 {
        sim.step();
    }
    assert!(
        (sim.state().qd[elbow] - before).abs() < 0.5 * before.abs(),
        "{engine}: it coasts once the offset is gone"
    );
}

#[test]
fn applied_torques_never_exceed_effort_limits_explicit_pd() {
    torques_within_effort(
        "applied_torques_never_exceed_effort_limits_explicit_pd",
        &[Actuator::ExplicitPd],
        0.0,
    );
}

#[test]
fn joint_limits_hold_when_targets_exceed_them() {
    // Rapier enables a limit constraint once a joint is past its limit at a step start, so a joint
    // whipping at q̇ overshoots by about q̇·dt before the stop acts (worst measured here: 0.13 rad under
    // the motor rows, 0.10 under the springs), and 4 PGS iterations take a few steps to push it back.
    const HARD_BOUND: f64 = 0.15;
    const SOFT_BOUND: f64 = 0.02;
    for engine in engines("joint_limits_hold_when_targets_exceed_them") {
        for actuator in [Actuator::ImplicitSpring, Actuator::ImplicitMotor] {
            limits_hold(engine, actuator, HARD_BOUND, SOFT_BOUND);
        }
    }
}

fn limits_hold(engine: Engine, actuator: Actuator, hard_bound: f64, soft_bound: f64) {
    let (mut worst, mut beyond_soft, mut samples) = (0.0f64, 0usize, 0usize);
    drive_beyond_limits(engine, actuator, |model, sim| {
        for (q, joint) in sim.state().q.iter().zip(&model.joints) {
            let excess = (joint.lower - q).max(q - joint.upper).max(0.0);
            worst = worst.max(excess);
            beyond_soft += (excess > soft_bound) as usize;
            samples += 1;
            assert!(
                excess <= hard_bound,
                "{engine} {actuator:?}: {}: q = {q} outside [{}, {}]",
                joint.name,
                joint.lower,
                joint.upper
            );
        }
    });
    let fraction = beyond_soft as f64 / samples as f64;
    eprintln!(
        "{engine} {actuator:?}: worst limit overshoot {worst:.4} rad; {:.3} % of samples beyond {soft_bound} rad",
        100.0 * fraction
    );
    // MuJoCo's limits are soft constraints (a 10 ms time constant at the stiffest stable setting):
    // a joint pressed into its stop sits slightly beyond it for longer than under rapier's hard stop
    // (measured: 0.72 % of samples beyond 0.02 rad against rapier's 0.26–0.38 %).
    let allowed = match engine {
        Engine::Rapier => 0.005,
        Engine::Mujoco => 0.01,
    };
    assert!(
        fraction < allowed,
        "{engine} {actuator:?}: {} % of samples beyond {soft_bound} rad",
        100.0 * fraction
    );
}

#[test]
fn explicit_pd_reports_the_clamped_pd_law_of_the_step_start() {
    for engine in engines("explicit_pd_reports_the_clamped_pd_law_of_the_step_start") {
        explicit_pd_reports_the_law(engine);
    }
}

fn explicit_pd_reports_the_law(engine: Engine) {
    let model = RobotModel::h1();
    let config = SimConfig {
        actuator: Actuator::ExplicitPd,
        ..SimConfig::default()
    };
    let mut sim = build(engine, &model, &config, &PhysicsParams::nominal(&model));
    let targets: Vec<f64> = model.joints.iter().map(|j| j.upper).collect();
    sim.set_joint_targets(&targets).unwrap();
    for _ in 0..5 {
        let before = sim.state();
        sim.step();
        for (j, joint) in model.joints.iter().enumerate() {
            let law = joint.stiffness * (targets[j] - before.q[j]) - joint.damping * before.qd[j];
            let expected = law.clamp(-joint.effort, joint.effort);
            assert!(
                (sim.applied_torques()[j] - expected).abs() < 1e-3 * joint.effort.max(1.0),
                "{engine}: {}",
                joint.name
            );
        }
    }
}
