//! Benchmark of the rapier H1 against MuJoCo on the same robot model, dt and gains, in the same run:
//! physics steps per second (1 world on 1 thread; N worlds on all cores), and fidelity figures for a set
//! of solver settings (standing drift, trajectory difference to MuJoCo under a fixed action sequence).
//! Both engines are stepped from Rust through the project's `Simulator` interface; MuJoCo is the
//! `mujoco` engine on the generated MJCF (implicitfast, the same PD law).
//!
//! `eval "$(scripts/setup-mujoco.sh)" && cargo run --release -p hover-actor --features mujoco --example
//! sim_bench [-- --quick]`; built without the feature, the MuJoCo columns are skipped.

use std::collections::HashMap;
use std::time::Instant;

use anyhow::{Context, Result};
use hover_actor::sim::{simulator, Actuator, Engine, GroundPairs, LimitRows, PhysicsParams, SimConfig, Simulator};
use hover_core::math::DVec3;
use hover_core::robot::RobotModel;
use rayon::prelude::*;

/// MuJoCo's figures of the same scenarios: the speed of one standing world and the trajectories.
struct Reference {
    steps_per_second: f64,
    trajectories: HashMap<&'static str, Vec<Vec<f64>>>,
}

/// Height (m) the `air` scenario starts above the spawn height: the robot falls freely for its 1 s, so
/// that the articulation and the actuators are compared without contacts.
const AIR_LIFT: f64 = 6.0;

/// Control-step targets of the scenarios: standing still 10 s, 4 s of upper-body waving, and 1 s of
/// whole-body waving in free fall.
fn scenarios(model: &RobotModel, control_dt: f64) -> Vec<(&'static str, Vec<Vec<f64>>)> {
    let default = model.default_q();
    let stand = vec![default.clone(); (10.0 / control_dt) as usize];
    let swing = |k: usize, upper_only: bool| -> Vec<f64> {
        let t = k as f64 * control_dt;
        model
            .joints
            .iter()
            .enumerate()
            .map(|(j, joint)| {
                let amplitude = if joint.lower_body && upper_only { 0.0 } else { 0.5 };
                let swing = amplitude * (std::f64::consts::TAU * (0.5 + 0.1 * j as f64) * t).sin();
                (default[j] + swing).clamp(joint.lower, joint.upper)
            })
            .collect()
    };
    let wave = (0..(4.0 / control_dt) as usize).map(|k| swing(k, true)).collect();
    let air = (0..(1.0 / control_dt) as usize).map(|k| swing(k, false)).collect();
    vec![("stand", stand), ("wave", wave), ("air", air)]
}

/// Pelvis position and joint angles after each control step.
fn rows(sim: &mut dyn Simulator, model: &RobotModel, targets: &[Vec<f64>], lift: f64) -> Result<Vec<Vec<f64>>> {
    let mut start = hover_core::state::RobotState::default_standing(model);
    start.root.translation.z += lift;
    sim.reset(&start)?;
    let mut rows = Vec::with_capacity(targets.len());
    for t in targets {
        sim.step_control(t)?;
        let s = sim.state();
        let mut row = s.root.translation.to_array().to_vec();
        row.extend(&s.q);
        rows.push(row);
    }
    Ok(rows)
}

struct Fidelity {
    stand_height_drift: f64,
    stand_xy_drift: f64,
    wave_vs_mujoco_height_rms: Option<f64>,
    wave_vs_mujoco_q_rms: Option<f64>,
    stand_vs_mujoco_height: Option<f64>,
    air_vs_mujoco_q_rms: Option<f64>,
}

fn rms(values: impl Iterator<Item = f64>) -> f64 {
    let (sum, n) = values.fold((0.0, 0usize), |(s, n), v| (s + v * v, n + 1));
    (sum / n.max(1) as f64).sqrt()
}

fn fidelity(
    model: &RobotModel,
    config: &SimConfig,
    params: &PhysicsParams,
    scenario: &[(&'static str, Vec<Vec<f64>>)],
    mujoco: Option<&Reference>,
) -> Result<Fidelity> {
    let trajectories = trajectories(model, config, params, scenario)?;
    let (stand, wave, air) = (&trajectories["stand"], &trajectories["wave"], &trajectories["air"]);
    let start = model.spawn_height;
    let last = stand.last().context("empty scenario")?;
    let reference = |name: &str| mujoco.and_then(|m| m.trajectories.get(name));
    let (mut wave_h, mut wave_q, mut stand_h, mut air_q) = (None, None, None, None);
    let q_rms = |a: &[Vec<f64>], b: &[Vec<f64>]| {
        rms(a
            .iter()
            .zip(b)
            .flat_map(|(a, b)| (3..a.len()).map(move |i| a[i] - b[i])))
    };
    if let Some(reference) = reference("air") {
        air_q = Some(q_rms(air, reference));
    }
    if let Some(reference) = reference("wave") {
        wave_h = Some(rms(wave.iter().zip(reference).map(|(a, b)| a[2] - b[2])));
        wave_q = Some(q_rms(wave, reference));
    }
    if let Some(reference) = reference("stand") {
        stand_h = reference.last().map(|b| last[2] - b[2]);
    }
    Ok(Fidelity {
        stand_height_drift: stand.iter().map(|r| (r[2] - start).abs()).fold(0.0, f64::max),
        stand_xy_drift: DVec3::new(last[0], last[1], 0.0).length(),
        wave_vs_mujoco_height_rms: wave_h,
        wave_vs_mujoco_q_rms: wave_q,
        stand_vs_mujoco_height: stand_h,
        air_vs_mujoco_q_rms: air_q,
    })
}

/// Each scenario's rows (pelvis position and joint angles per control step) on `config`'s engine.
fn trajectories(
    model: &RobotModel,
    config: &SimConfig,
    params: &PhysicsParams,
    scenario: &[(&'static str, Vec<Vec<f64>>)],
) -> Result<HashMap<&'static str, Vec<Vec<f64>>>> {
    let mut sim = simulator(model, config, params)?;
    scenario
        .iter()
        .map(|(name, targets)| {
            let lift = if *name == "air" { AIR_LIFT } else { 0.0 };
            Ok((*name, rows(sim.as_mut(), model, targets, lift)?))
        })
        .collect()
}

/// Physics steps per second of one world on the calling thread, standing (the robot must still stand at
/// the end, or the figure would time a robot lying down).
fn single_world_speed(model: &RobotModel, config: &SimConfig, params: &PhysicsParams, steps: usize) -> Result<f64> {
    let mut sim = simulator(model, config, params)?;
    sim.set_joint_targets(&model.default_q())?;
    for _ in 0..200 {
        sim.step();
    }
    let start = Instant::now();
    for _ in 0..steps {
        sim.step();
    }
    let elapsed = start.elapsed().as_secs_f64();
    let height = sim.state().root.translation.z;
    anyhow::ensure!(
        height > 0.9 && !sim.non_foot_ground_contact(),
        "{}: the robot fell while it was timed (pelvis at {height:.3} m)",
        config.engine
    );
    Ok(steps as f64 / elapsed)
}

/// Total physics steps per second of `worlds` worlds stepped in parallel by rayon.
fn parallel_speed(
    model: &RobotModel,
    config: &SimConfig,
    params: &PhysicsParams,
    worlds: usize,
    steps: usize,
) -> Result<f64> {
    let mut sims = (0..worlds)
        .map(|_| {
            let mut sim = simulator(model, config, params)?;
            sim.set_joint_targets(&model.default_q())?;
            Ok(sim)
        })
        .collect::<Result<Vec<_>>>()?;
    let start = Instant::now();
    sims.par_iter_mut().for_each(|sim| {
        for _ in 0..steps {
            sim.step();
        }
    });
    Ok((worlds * steps) as f64 / start.elapsed().as_secs_f64())
}

/// MuJoCo's speed and trajectories under `config`, or why there are none.
fn run_mujoco(
    model: &RobotModel,
    config: &SimConfig,
    params: &PhysicsParams,
    scenario: &[(&'static str, Vec<Vec<f64>>)],
    steps: usize,
) -> Result<Reference> {
    let config = SimConfig {
        engine: Engine::Mujoco,
        ..config.clone()
    };
    Ok(Reference {
        steps_per_second: single_world_speed(model, &config, params, steps)?,
        trajectories: trajectories(model, &config, params, scenario)?,
    })
}

fn opt(v: Option<f64>, scale: f64, decimals: usize, unit: &str) -> String {
    v.map_or("-".into(), |v| format!("{:.decimals$} {unit}", v * scale))
}

/// The step's levers (docs/simulation.md), each alone and all together, against the settings before
/// them: speed as the median of interleaved rounds (so that a noisy neighbour slows every variant
/// alike), and the fidelity figures of each.
fn print_levers(
    model: &RobotModel,
    base: &SimConfig,
    params: &PhysicsParams,
    scenario: &[(&'static str, Vec<Vec<f64>>)],
    mujoco: Option<&Reference>,
    steps: usize,
) -> Result<()> {
    let before = SimConfig {
        actuator: Actuator::ImplicitMotor,
        limit_rows: LimitRows::Always,
        ccd: true,
        ground_pairs: GroundPairs::Always,
        ..base.clone()
    };
    let variants: Vec<(&str, SimConfig)> = vec![
        ("before: motor rows, limit rows, CCD, all ground pairs", before.clone()),
        (
            "limit rows only beyond the limit",
            SimConfig {
                limit_rows: LimitRows::BeyondLimit,
                ..before.clone()
            },
        ),
        (
            "PD as implicit spring + damper",
            SimConfig {
                actuator: Actuator::ImplicitSpring,
                ..before.clone()
            },
        ),
        (
            "CCD off",
            SimConfig {
                ccd: false,
                ..before.clone()
            },
        ),
        (
            "ground pairs only near the ground",
            SimConfig {
                ground_pairs: GroundPairs::NearGround,
                ..before
            },
        ),
        ("all levers (the default)", base.clone()),
    ];
    const ROUNDS: usize = 5;
    let mut samples = vec![Vec::with_capacity(ROUNDS); variants.len()];
    for _ in 0..ROUNDS {
        for ((_, config), speeds) in variants.iter().zip(&mut samples) {
            speeds.push(single_world_speed(model, config, params, steps / 2)?);
        }
    }
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let speeds: Vec<f64> = samples.iter_mut().map(median).collect();
    let mujoco_speed = mujoco.map(|m| m.steps_per_second);
    println!();
    println!(
        "{:<52} {:>9} {:>9} {:>10} {:>11} {:>11} {:>11}",
        "lever (1 world, 1 thread)", "µs/step", "speedup", "÷ mujoco", "stand Δz", "stand Δxy", "wave q-mj"
    );
    for ((name, config), speed) in variants.iter().zip(&speeds) {
        let f = fidelity(model, config, params, scenario, mujoco)?;
        println!(
            "{name:<52} {:>9.1} {:>8.2}× {:>10} {:>11} {:>11} {:>11}",
            1e6 / speed,
            speed / speeds[0],
            mujoco_speed.map_or("-".to_string(), |m| format!("{:.3}", speed / m)),
            format!("{:.1} mm", f.stand_height_drift * 1e3),
            format!("{:.1} mm", f.stand_xy_drift * 1e3),
            opt(f.wave_vs_mujoco_q_rms, 1.0, 3, "rad"),
        );
    }
    Ok(())
}

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let quick = args.iter().any(|a| a == "--quick");
    let steps = if quick { 2_000 } else { 20_000 };
    let model = RobotModel::h1();
    let params = PhysicsParams::fixed_target_standing(&model);
    let base = SimConfig::default();
    let scenario = scenarios(&model, base.control_dt());

    let mujoco = match run_mujoco(&model, &base, &params, &scenario, steps) {
        Ok(v) => Some(v),
        Err(e) => {
            eprintln!("MuJoCo skipped: {e:#}");
            None
        }
    };

    let threads = rayon::current_num_threads();
    let worlds = 4 * threads;
    let single = single_world_speed(&model, &base, &params, steps)?;
    let parallel = parallel_speed(&model, &base, &params, worlds, steps / 4)?;
    println!(
        "robot {} ({} bodies, {} joints), dt {} s, standing gains",
        model.name,
        model.bodies.len(),
        model.num_joints(),
        base.dt
    );
    println!(
        "rapier  1 world, 1 thread:         {single:>9.0} steps/s ({:.1} µs/step)",
        1e6 / single
    );
    println!(
        "rapier  {worlds} worlds, {threads} threads (rayon): {parallel:>9.0} steps/s ({:.0} per thread)",
        parallel / threads as f64
    );
    if let Some(m) = mujoco.as_ref().map(|m| m.steps_per_second) {
        println!(
            "mujoco  1 world, 1 thread (implicitfast): {m:>9.0} steps/s ({:.1} µs/step)",
            1e6 / m
        );
        println!("ratio rapier/mujoco (1 thread): {:.3}", single / m);
    }

    print_levers(&model, &base, &params, &scenario, mujoco.as_ref(), steps)?;

    println!();
    println!(
        "{:<34} {:>10} {:>12} {:>11} {:>14} {:>12} {:>12} {:>12}",
        "settings", "steps/s", "stand Δz", "stand Δxy", "stand z-mj", "wave z-mj", "wave q-mj", "air q-mj"
    );
    let variants: Vec<(&str, SimConfig)> = vec![
        ("default: 1 substep × 4 PGS, 240 Hz", base.clone()),
        (
            "1 × 2 PGS",
            SimConfig {
                pgs_iterations: 2,
                ..base.clone()
            },
        ),
        (
            "1 × 1 PGS",
            SimConfig {
                pgs_iterations: 1,
                ..base.clone()
            },
        ),
        (
            "1 × 8 PGS",
            SimConfig {
                pgs_iterations: 8,
                ..base.clone()
            },
        ),
        (
            "2 substeps × 2 PGS",
            SimConfig {
                solver_iterations: 2,
                pgs_iterations: 2,
                ..base.clone()
            },
        ),
        (
            "no stabilisation pass",
            SimConfig {
                stabilization_iterations: 0,
                ..base.clone()
            },
        ),
        (
            "contact 120 Hz",
            SimConfig {
                contact_natural_frequency: 120.0,
                ..base.clone()
            },
        ),
        (
            "contact 480 Hz",
            SimConfig {
                contact_natural_frequency: 480.0,
                ..base.clone()
            },
        ),
        (
            "contact damping ratio 1",
            SimConfig {
                contact_damping_ratio: 1.0,
                ..base.clone()
            },
        ),
        (
            "self-collision on",
            SimConfig {
                self_collision: true,
                ..base.clone()
            },
        ),
        (
            "explicit PD actuator",
            SimConfig {
                actuator: Actuator::ExplicitPd,
                ..base.clone()
            },
        ),
    ];
    for (name, config) in &variants {
        // A variant whose robot falls is timed anyway: its fall is the finding.
        let speed = single_world_speed(&model, config, &params, steps / 4).unwrap_or(f64::NAN);
        let f = fidelity(&model, config, &params, &scenario, mujoco.as_ref())?;
        println!(
            "{name:<34} {speed:>10.0} {:>12} {:>11} {:>14} {:>12} {:>12} {:>12}",
            format!("{:.1} mm", f.stand_height_drift * 1e3),
            format!("{:.1} mm", f.stand_xy_drift * 1e3),
            opt(f.stand_vs_mujoco_height, 1e3, 1, "mm"),
            opt(f.wave_vs_mujoco_height_rms, 1e3, 1, "mm"),
            opt(f.wave_vs_mujoco_q_rms, 1.0, 3, "rad"),
            opt(f.air_vs_mujoco_q_rms, 1.0, 4, "rad"),
        );
    }
    Ok(())
}
