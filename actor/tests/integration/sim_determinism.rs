//! Determinism contracts: the same state and actions give bit-identical trajectories, a reset
//! simulator steps exactly as a fresh one, and leaving out the limit rows that cannot push, or the
//! ground's pairs with the bodies far from it, or asking the engine for its body frames, changes
//! nothing.

use hover_actor::sim::{Actuator, GroundPairs, LimitRows, PhysicsParams, RobotSim, SimConfig, Simulator};
use hover_core::math::DVec3;
use hover_core::robot::RobotModel;
use hover_core::state::RobotState;

use crate::sim_support::{build, engines};

fn state_bits(state: &RobotState) -> Vec<u64> {
    let t = state.root.translation;
    let r = state.root.rotation;
    let (l, a) = (state.root_twist.linear, state.root_twist.angular);
    [t.x, t.y, t.z, r.x, r.y, r.z, r.w, l.x, l.y, l.z, a.x, a.y, a.z]
        .iter()
        .chain(&state.q)
        .chain(&state.qd)
        .map(|v| v.to_bits())
        .collect()
}

/// A fixed action sequence: each joint swings about its default at its own frequency.
fn targets(model: &RobotModel, step: usize) -> Vec<f64> {
    model
        .joints
        .iter()
        .enumerate()
        .map(|(j, joint)| joint.default_position + 0.25 * (step as f64 * 0.05 * (1.0 + j as f64 * 0.1)).sin())
        .collect()
}

fn trajectory(sim: &mut dyn Simulator, model: &RobotModel, steps: usize) -> Vec<Vec<u64>> {
    (0..steps)
        .map(|step| {
            sim.step_control(&targets(model, step)).unwrap();
            let mut bits = state_bits(&sim.state());
            bits.extend(sim.applied_torques().iter().map(|t| t.to_bits()));
            bits.extend(
                sim.foot_contact_forces()
                    .iter()
                    .flat_map(|f| f.to_array())
                    .map(f64::to_bits),
            );
            bits
        })
        .collect()
}

#[test]
fn same_state_and_actions_give_bit_identical_trajectories() {
    let model = RobotModel::h1();
    let params = PhysicsParams::nominal(&model);
    for engine in engines("same_state_and_actions_give_bit_identical_trajectories") {
        let mut a = build(engine, &model, &SimConfig::default(), &params);
        let mut b = build(engine, &model, &SimConfig::default(), &params);
        assert_eq!(
            trajectory(a.as_mut(), &model, 150),
            trajectory(b.as_mut(), &model, 150),
            "{engine}"
        );
    }
}

#[test]
fn reset_simulator_steps_exactly_as_a_fresh_one() {
    let model = RobotModel::h1();
    let params = PhysicsParams::nominal(&model);
    for engine in engines("reset_simulator_steps_exactly_as_a_fresh_one") {
        let mut used = build(engine, &model, &SimConfig::default(), &params);
        trajectory(used.as_mut(), &model, 60);
        used.reset(&RobotState::default_standing(&model)).unwrap();
        used.set_joint_targets(&model.default_q()).unwrap();
        let mut fresh = build(engine, &model, &SimConfig::default(), &params);
        assert_eq!(
            trajectory(used.as_mut(), &model, 100),
            trajectory(fresh.as_mut(), &model, 100),
            "{engine}"
        );
    }
}

#[test]
fn limit_rows_only_beyond_the_limit_step_bit_identically_to_rows_every_step() {
    let model = RobotModel::h1();
    let params = PhysicsParams::nominal(&model);
    for actuator in [Actuator::ImplicitSpring, Actuator::ImplicitMotor] {
        let sim = |limit_rows| {
            let config = SimConfig {
                actuator,
                limit_rows,
                ..SimConfig::default()
            };
            RobotSim::new(&model, &config, &params).unwrap()
        };
        let (mut beyond, mut always) = (sim(LimitRows::BeyondLimit), sim(LimitRows::Always));
        assert_eq!(
            trajectory(&mut beyond, &model, 150),
            trajectory(&mut always, &model, 150),
            "{actuator:?}"
        );
    }
}

#[test]
fn ground_pairs_only_near_the_ground_step_bit_identically_to_every_pair() {
    // The upper body waves and the legs stand: only the feet come near the ground.
    let model = RobotModel::h1();
    let params = PhysicsParams::fixed_target_standing(&model);
    let sim = |ground_pairs| {
        let config = SimConfig {
            ground_pairs,
            ..SimConfig::default()
        };
        RobotSim::new(&model, &config, &params).unwrap()
    };
    let waving = |step: usize| -> Vec<f64> {
        let swinging = targets(&model, step);
        model
            .joints
            .iter()
            .zip(swinging)
            .map(|(joint, target)| {
                if joint.lower_body {
                    joint.default_position
                } else {
                    target
                }
            })
            .collect()
    };
    let (mut near, mut always) = (sim(GroundPairs::NearGround), sim(GroundPairs::Always));
    for step in 0..150 {
        for sim in [&mut near, &mut always] {
            sim.step_control(&waving(step)).unwrap();
        }
        assert!(!always.non_foot_ground_contact(), "step {step}");
        assert_eq!(state_bits(&near.state()), state_bits(&always.state()), "step {step}");
        assert_eq!(near.applied_torques(), always.applied_torques(), "step {step}");
        assert_eq!(near.foot_contact_forces(), always.foot_contact_forces(), "step {step}");
    }
}

#[test]
fn asking_the_engine_for_its_body_frames_changes_no_step() {
    // MuJoCo answers by running the first stage of its next step early and keeping the last step's
    // contacts: neither the trajectory nor what is read of the step may notice.
    let model = RobotModel::h1();
    let params = PhysicsParams::nominal(&model);
    for engine in engines("asking_the_engine_for_its_body_frames_changes_no_step") {
        let mut asked = build(engine, &model, &SimConfig::default(), &params);
        let mut unasked = build(engine, &model, &SimConfig::default(), &params);
        let (mut poses, mut twists) = (Vec::new(), Vec::new());
        let mut forces = [
            vec![DVec3::ZERO; model.bodies.len()],
            vec![DVec3::ZERO; model.bodies.len()],
        ];
        for step in 0..150 {
            for sim in [&mut asked, &mut unasked] {
                sim.step_control(&targets(&model, step)).unwrap();
                if step == 60 {
                    sim.apply_root_push(DVec3::new(0.8, -0.3, 0.0)).unwrap();
                }
            }
            asked.engine_body_frames_into(&mut poses, &mut twists);
            if step % 2 == 0 {
                // Asked twice: the second answer runs nothing.
                asked.engine_body_frames_into(&mut poses, &mut twists);
            }
            let at = format!("{engine}, step {step}");
            assert_eq!(state_bits(&asked.state()), state_bits(&unasked.state()), "{at}");
            assert_eq!(asked.applied_torques(), unasked.applied_torques(), "{at}");
            asked.ground_contact_forces(&mut forces[0]);
            unasked.ground_contact_forces(&mut forces[1]);
            assert_eq!(forces[0], forces[1], "{at}");
            assert_eq!(
                asked.non_foot_ground_contacts(),
                unasked.non_foot_ground_contacts(),
                "{at}"
            );
        }
    }
}
