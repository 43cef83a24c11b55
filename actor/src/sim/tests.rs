//! Checks that need the solver's internals: the reported actuator torques against the velocity change
//! the solver produced, for both implicit actuators.

use hover_core::math::DVec3;
use hover_core::robot::RobotModel;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rapier3d::math::{DVector, Real};

use super::{Actuator, PhysicsParams, RobotSim, SimConfig, Simulator};

/// Runs one physics step of `sim` and of a copy without actuators (effort 0) from the same state, and
/// returns (the velocity change the actuators caused, the change the reported torques predict through
/// the unactuated robot's mass matrix: a spring's implicit terms belong to its torque, not to the robot).
fn motor_velocity_change(model: &RobotModel, sim: &mut RobotSim) -> (DVector, DVector) {
    let mut passive_model = model.clone();
    for j in &mut passive_model.joints {
        j.effort = 0.0;
    }
    let mut passive = RobotSim::new(&passive_model, sim.config(), sim.physics_params()).unwrap();
    passive.set_state(&sim.state()).unwrap();
    passive.set_joint_targets(sim.joint_targets()).unwrap();
    sim.step();
    passive.step();
    let observed = velocity(sim) - velocity(&passive);
    let mut predicted = DVector::zeros(observed.len());
    for (j, &dof) in sim.dofs.iter().enumerate() {
        predicted[dof] = (sim.applied_torques()[j] * sim.config().dt) as Real;
    }
    passive.multibody().inv_augmented_mass().solve_mut(&mut predicted);
    (observed, predicted)
}

fn velocity(sim: &RobotSim) -> DVector {
    sim.multibody().generalized_velocity().into_owned()
}

#[test]
fn reported_motor_torques_match_the_solver_velocity_change() {
    // (PGS iterations, bound on the median relative error, bound on the worst one). The default 4
    // iterations do not always converge where saturated motors couple (0.65 in one of these ten); 50 do.
    for (pgs_iterations, median_bound, worst_bound) in [(4, 1e-2, 1.0), (50, 1e-2, 1e-2)] {
        reported_torques_match(
            Actuator::ImplicitMotor,
            pgs_iterations,
            Targets::Wide,
            median_bound,
            worst_bound,
        );
    }
}

#[test]
fn reported_spring_torques_match_the_solver_velocity_change() {
    // Targets near the state, so that every joint is on its spring (measured: 0.002 to 0.5 % apart).
    reported_torques_match(Actuator::ImplicitSpring, 4, Targets::Near, 1e-2, 1e-2);
}

/// Where the random targets and velocities of [`reported_torques_match`] lie.
#[derive(Clone, Copy, Debug)]
enum Targets {
    /// Anywhere in the joint's range, velocities up to 2 rad/s.
    Wide,
    /// Within 0.05 rad of the joint's position, velocities up to 0.2 rad/s.
    Near,
}

fn reported_torques_match(
    actuator: Actuator,
    pgs_iterations: usize,
    targets: Targets,
    median_bound: f64,
    worst_bound: f64,
) {
    let model = RobotModel::h1();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut errors = Vec::new();
    let config = SimConfig {
        pgs_iterations,
        actuator,
        ..SimConfig::default()
    };
    let mut sim = RobotSim::new(&model, &config, &PhysicsParams::nominal(&model)).unwrap();
    for _ in 0..10 {
        let mut state = sim.state();
        state.root.translation = DVec3::new(0.0, 0.0, 3.0);
        let margin = |lo: f64, hi: f64| (lo + 0.1 * (hi - lo), hi - 0.1 * (hi - lo));
        state.q = model
            .joints
            .iter()
            .map(|j| {
                let (lo, hi) = margin(j.lower, j.upper);
                rng.random_range(lo..hi)
            })
            .collect();
        let speed = match targets {
            Targets::Wide => 2.0,
            Targets::Near => 0.2,
        };
        state.qd = model.joints.iter().map(|_| rng.random_range(-speed..speed)).collect();
        sim.set_state(&state).unwrap();
        let goal: Vec<f64> = model
            .joints
            .iter()
            .zip(&state.q)
            .map(|(j, &q)| match targets {
                Targets::Wide => {
                    let (lo, hi) = margin(j.lower, j.upper);
                    rng.random_range(lo..hi)
                }
                Targets::Near => q + rng.random_range(-0.05..0.05),
            })
            .collect();
        sim.set_joint_targets(&goal).unwrap();
        let (observed, predicted) = motor_velocity_change(&model, &mut sim);
        let error = (&observed - &predicted).norm() as f64 / (observed.norm() as f64).max(1e-6);

        eprintln!(
            "{actuator:?}, pgs {pgs_iterations}, {targets:?}: relative error {error:.2e}, |Δv| {:.3}",
            observed.norm()
        );
        errors.push(error);
    }
    errors.sort_by(f64::total_cmp);
    let (median, worst) = (errors[errors.len() / 2], errors[errors.len() - 1]);
    assert!(
        median < median_bound,
        "{actuator:?}, {pgs_iterations} PGS iterations: median error {median}"
    );
    assert!(
        worst < worst_bound,
        "{actuator:?}, {pgs_iterations} PGS iterations: worst error {worst}"
    );
}

/// The spring and the motor row apply one PD law; the motor reaches it by iterating.
#[test]
fn the_spring_steps_as_the_converged_motor() {
    let model = RobotModel::h1();
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let sim_with = |actuator, pgs_iterations| {
        let config = SimConfig {
            actuator,
            pgs_iterations,
            ..SimConfig::default()
        };
        RobotSim::new(&model, &config, &PhysicsParams::nominal(&model)).unwrap()
    };
    let (mut spring, mut motor) = (
        sim_with(Actuator::ImplicitSpring, 4),
        sim_with(Actuator::ImplicitMotor, 200),
    );
    let mut errors = Vec::new();
    for _ in 0..10 {
        let mut state = spring.state();
        state.root.translation = DVec3::new(0.0, 0.0, 3.0);
        state.q = model
            .joints
            .iter()
            .map(|j| rng.random_range(j.lower..j.upper))
            .collect();
        state.qd = model.joints.iter().map(|_| rng.random_range(-2.0..2.0)).collect();
        let targets: Vec<f64> = model
            .joints
            .iter()
            .map(|j| rng.random_range(j.lower..j.upper))
            .collect();
        for sim in [&mut spring, &mut motor] {
            sim.set_state(&state).unwrap();
            sim.set_joint_targets(&targets).unwrap();
        }
        let start = velocity(&spring);
        spring.step();
        motor.step();
        let error = f64::from((velocity(&spring) - velocity(&motor)).norm() / (velocity(&motor) - &start).norm());
        eprintln!("relative error {error:.2e}");
        errors.push(error);
    }
    // Measured: 0.04 to 1.3 % apart, the motor's residual after 200 iterations and f32 rounding.
    errors.sort_by(f64::total_cmp);
    assert!(errors[errors.len() / 2] < 1e-2, "median {errors:?}");
    assert!(errors[errors.len() - 1] < 3e-2, "worst {errors:?}");
}
