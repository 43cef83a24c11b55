//! Checks that need the solver's internals: the reported motor torques against the velocity change the
//! solver produced.

use hover_core::math::DVec3;
use hover_core::robot::RobotModel;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rapier3d::math::{DVector, Real};

use super::{PhysicsParams, RobotSim, SimConfig};

/// Runs one physics step of `sim` and of a copy without actuators (effort 0) from the same state, and
/// returns (the velocity change the motors caused, the change the reported torques predict).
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
    let observed = sim.multibody().generalized_velocity() - passive.multibody().generalized_velocity();
    let mut generalized_impulse = DVector::zeros(observed.len());
    for (j, &dof) in sim.dofs.iter().enumerate() {
        generalized_impulse[dof] = (sim.applied_torques()[j] * sim.config().dt) as Real;
    }
    let mut predicted = generalized_impulse;
    sim.multibody().inv_augmented_mass().solve_mut(&mut predicted);
    (observed, predicted)
}

#[test]
fn reported_motor_torques_match_the_solver_velocity_change() {
    let model = RobotModel::h1();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    // (PGS iterations, bound on the median relative error, bound on the worst one). The default 4
    // iterations do not always converge where saturated motors couple; 50 do.
    for (pgs_iterations, median_bound, worst_bound) in [(4, 1e-2, 0.5), (50, 1e-2, 1e-2)] {
        let mut errors = Vec::new();
        let config = SimConfig {
            pgs_iterations,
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
            state.qd = model.joints.iter().map(|_| rng.random_range(-2.0..2.0)).collect();
            sim.set_state(&state).unwrap();
            let targets: Vec<f64> = model
                .joints
                .iter()
                .map(|j| {
                    let (lo, hi) = margin(j.lower, j.upper);
                    rng.random_range(lo..hi)
                })
                .collect();
            sim.set_joint_targets(&targets).unwrap();
            let (observed, predicted) = motor_velocity_change(&model, &mut sim);
            let error = (&observed - &predicted).norm() as f64 / (observed.norm() as f64).max(1e-6);

            eprintln!(
                "pgs {pgs_iterations}: relative error {error:.2e}, |Δv| {:.3}",
                observed.norm()
            );
            errors.push(error);
        }
        errors.sort_by(f64::total_cmp);
        let (median, worst) = (errors[errors.len() / 2], errors[errors.len() - 1]);
        assert!(
            median < median_bound,
            "{pgs_iterations} PGS iterations: median error {median}"
        );
        assert!(
            worst < worst_bound,
            "{pgs_iterations} PGS iterations: worst error {worst}"
        );
    }
}
