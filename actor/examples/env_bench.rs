//! Environment steps per second against raw physics steps per second of the same worlds, in one run.
//!
//! `cargo run --release -p hover-actor --example env_bench -- [num_envs] [policy_steps] [rounds] [engine]`
//! (engine `rapier`, the default, or `mujoco` with `--features mujoco`).
//!
//! The environment is timed as each training phase runs it, writing that phase's observations: the
//! oracle's PPO (teacher and critic) and the student's DAgger (teacher, student, reference action). Its
//! work beyond physics (reference sampling, kinematics, observations, rewards, terminations, resets) is
//! the overhead printed per phase; the target is at most 5 %.

use std::sync::Arc;
use std::time::Instant;

use hover_actor::env::{EnvConfig, ObservationSet, VecEnv};
use hover_actor::role::phase_observations;
use hover_actor::sim::{simulator, Engine, PhysicsParams, SimConfig};
use hover_core::motion::builtin;
use hover_core::robot::RobotModel;
use hover_core::state::RobotState;
use rand::{Rng, SeedableRng};
use rayon::prelude::*;

/// The observations each training phase asks the environment for, named as the phases name them
/// (`train::phase`), through the mapping the actor uses for a phase.
fn phases() -> Result<[(&'static str, ObservationSet); 2], Box<dyn std::error::Error>> {
    let set = |names: &[&str]| phase_observations(&names.iter().map(|n| n.to_string()).collect::<Vec<_>>());
    Ok([
        ("oracle PPO (teacher, critic)", set(&["teacher", "critic"])?),
        (
            "student DAgger (teacher, student, reference action)",
            set(&["teacher", "student", "reference_action"])?,
        ),
    ])
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let num_envs: usize = args.get(1).map(|s| s.parse()).transpose()?.unwrap_or(16);
    let policy_steps: usize = args.get(2).map(|s| s.parse()).transpose()?.unwrap_or(200);
    let engine: Engine = args.get(4).map(|s| s.parse()).transpose()?.unwrap_or_default();
    let model = RobotModel::h1();
    let config = EnvConfig {
        num_envs,
        seed: 1,
        sim: SimConfig {
            engine,
            ..SimConfig::default()
        },
        ..EnvConfig::default()
    };
    let decimation = config.sim.decimation;
    let library = Arc::new(builtin::library());
    println!(
        "{engine}: {num_envs} environments, {policy_steps} policy steps, {} threads",
        rayon::current_num_threads()
    );

    // Small random actions: the robots move, fall now and then, and reset, as in training.
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    let actions: Vec<Vec<f32>> = (0..policy_steps)
        .map(|_| {
            (0..num_envs * model.num_joints())
                .map(|_| rng.random_range(-0.3f32..0.3))
                .collect()
        })
        .collect();

    // Rounds alternate between the environments and the raw worlds so that all see the same machine
    // load; the fastest round of each is reported (interference only ever slows a round down).
    let rounds: usize = args.get(3).map(|s| s.parse()).transpose()?.unwrap_or(5);
    let mut envs = phases()?
        .into_iter()
        .map(|(name, observations)| {
            let config = EnvConfig {
                observations,
                ..config.clone()
            };
            Ok((name, VecEnv::new(&model, &config, library.clone())?, f64::INFINITY, 0))
        })
        .collect::<Result<Vec<_>, Box<dyn std::error::Error>>>()?;
    let mut worlds = (0..num_envs)
        .map(|_| simulator(&model, &config.sim, &PhysicsParams::nominal(&model)))
        .collect::<Result<Vec<_>, _>>()?;
    let standing = RobotState::default_standing(&model);
    let mut raw_seconds = f64::INFINITY;
    for _ in 0..rounds {
        for (_, env, env_seconds, episodes) in &mut envs {
            let start = Instant::now();
            for a in &actions {
                *episodes += env.step(a)?.finished.len();
            }
            *env_seconds = env_seconds.min(start.elapsed().as_secs_f64());
        }

        let start = Instant::now();
        for (step, a) in actions.iter().enumerate() {
            worlds
                .par_iter_mut()
                .zip(a.par_chunks(model.num_joints()))
                .try_for_each(|(sim, action)| {
                    // Restart fallen robots as the environment would, so both run comparable states.
                    if step % 50 == 0 {
                        sim.set_state(&standing)?;
                    }
                    let targets: Vec<f64> = model
                        .joints
                        .iter()
                        .zip(action)
                        .map(|(j, a)| j.default_position + 0.25 * f64::from(*a))
                        .collect();
                    sim.step_control(&targets)
                })?;
        }
        raw_seconds = raw_seconds.min(start.elapsed().as_secs_f64());
    }
    let physics_steps = (num_envs * policy_steps * decimation) as f64;
    println!("raw physics: {:.0} physics steps/s", physics_steps / raw_seconds);
    for (name, env, env_seconds, episodes) in &envs {
        println!("{name}:");
        println!(
            "  environment: {:.0} env steps/s ({:.0} physics steps/s), {episodes} episodes ended",
            physics_steps / decimation as f64 / env_seconds,
            physics_steps / env_seconds
        );
        let timing = env.timing();
        let inside = timing.physics.as_secs_f64() / timing.total.as_secs_f64();
        println!(
            "  inside the environment, same worlds: physics time / step time = {inside:.3} (overhead {:.1} %)",
            (1.0 / inside - 1.0) * 100.0
        );
        println!(
            "  wall clock, separate standing worlds / environment: {:.3}",
            raw_seconds / env_seconds
        );
    }
    Ok(())
}
