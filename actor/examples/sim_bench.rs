//! Benchmark of the rapier H1 against MuJoCo on the same robot file, dt and gains, in the same run:
//! physics steps per second (1 world on 1 thread; N worlds on all cores), and fidelity figures for a set
//! of solver settings (standing drift, trajectory difference to MuJoCo under a fixed action sequence).
//!
//! `cargo run --release -p hover-actor --example sim_bench [-- --quick] [--mujoco-integrator NAME]`
//! (MuJoCo's integrator, `implicitfast` by default). MuJoCo comes from
//! `scripts/setup-bench.sh` (or `HOVER_BENCH_PYTHON`); without it the MuJoCo columns are skipped.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use anyhow::{bail, Context, Result};
use hover_actor::sim::{Actuator, LimitRows, PhysicsParams, RobotSim, SimConfig};
use hover_core::math::DVec3;
use hover_core::robot::RobotModel;
use rayon::prelude::*;
use serde_json::{json, Value};

const ROBOT_TOML: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../assets/robots/h1/h1.toml");
const MUJOCO_SCRIPT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../bench/mujoco_step.py");

/// Gains of fixed-target standing (as the standing test): hips and knees ×5, ankles ×40, leg damping ×3.
fn standing_params(model: &RobotModel) -> PhysicsParams {
    let mut params = PhysicsParams::nominal(model);
    for (j, joint) in model.joints.iter().enumerate() {
        if joint.lower_body {
            params.stiffness_scales[j] = if joint.name.contains("ankle") { 40.0 } else { 5.0 };
            params.damping_scales[j] = 3.0;
        }
    }
    params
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
fn rapier_rows(sim: &mut RobotSim, model: &RobotModel, targets: &[Vec<f64>], lift: f64) -> Result<Vec<Vec<f64>>> {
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
    scenario: &[(&str, Vec<Vec<f64>>)],
    mujoco: Option<&Value>,
) -> Result<Fidelity> {
    let mut sim = RobotSim::new(model, config, params)?;
    let stand = rapier_rows(&mut sim, model, &scenario[0].1, 0.0)?;
    let wave = rapier_rows(&mut sim, model, &scenario[1].1, 0.0)?;
    let air = rapier_rows(&mut sim, model, &scenario[2].1, AIR_LIFT)?;
    let start = model.spawn_height;
    let last = stand.last().context("empty scenario")?;
    let reference = |name: &str| -> Option<Vec<Vec<f64>>> {
        serde_json::from_value(mujoco?.get("trajectories")?.get(name)?.clone()).ok()
    };
    let (mut wave_h, mut wave_q, mut stand_h, mut air_q) = (None, None, None, None);
    let q_rms = |a: &[Vec<f64>], b: &[Vec<f64>]| {
        rms(a
            .iter()
            .zip(b)
            .flat_map(|(a, b)| (3..a.len()).map(move |i| a[i] - b[i])))
    };
    if let Some(reference) = reference("air") {
        air_q = Some(q_rms(&air, &reference));
    }
    if let Some(reference) = reference("wave") {
        wave_h = Some(rms(wave.iter().zip(&reference).map(|(a, b)| a[2] - b[2])));
        wave_q = Some(q_rms(&wave, &reference));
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

/// Physics steps per second of one world on the calling thread, standing.
fn single_world_speed(model: &RobotModel, config: &SimConfig, params: &PhysicsParams, steps: usize) -> Result<f64> {
    let mut sim = RobotSim::new(model, config, params)?;
    sim.set_joint_targets(&model.default_q())?;
    for _ in 0..200 {
        sim.step();
    }
    let start = Instant::now();
    for _ in 0..steps {
        sim.step();
    }
    Ok(steps as f64 / start.elapsed().as_secs_f64())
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
            let mut sim = RobotSim::new(model, config, params)?;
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

fn bench_python() -> Option<PathBuf> {
    if let Ok(p) = std::env::var("HOVER_BENCH_PYTHON") {
        return Some(PathBuf::from(p));
    }
    let cache = std::env::var_os("HOVER_CACHE").map(PathBuf::from).or_else(|| {
        std::env::var_os("XDG_CACHE_HOME")
            .map(PathBuf::from)
            .or_else(|| std::env::var_os("HOME").map(|h| Path::new(&h).join(".cache")))
            .map(|c| c.join("hover"))
    })?;
    let python = cache.join("bench-venv/bin/python");
    python.exists().then_some(python)
}

fn run_mujoco(
    config: &SimConfig,
    params: &PhysicsParams,
    scenario: &[(&str, Vec<Vec<f64>>)],
    steps: usize,
    integrator: &str,
) -> Result<Value> {
    let python = bench_python().context("no MuJoCo: run scripts/setup-bench.sh (or set HOVER_BENCH_PYTHON)")?;
    let file = std::env::temp_dir().join(format!("hover-sim-bench-{}.json", std::process::id()));
    let trajectories: serde_json::Map<String, Value> =
        scenario.iter().map(|(name, t)| (name.to_string(), json!(t))).collect();
    let spec = json!({
        "dt": config.dt,
        "decimation": config.decimation,
        "scales": {"stiffness": params.stiffness_scales, "damping": params.damping_scales},
        "trajectories": trajectories,
        "lift": {"air": AIR_LIFT},
    });
    std::fs::write(&file, spec.to_string())?;
    let output = Command::new(&python)
        .arg(MUJOCO_SCRIPT)
        .args(["--robot", ROBOT_TOML, "--scenario"])
        .arg(&file)
        .args(["--steps", &steps.to_string(), "--integrator", integrator])
        .output()
        .with_context(|| format!("running {}", python.display()))?;
    let _ = std::fs::remove_file(&file);
    if !output.status.success() {
        bail!("{MUJOCO_SCRIPT} failed: {}", String::from_utf8_lossy(&output.stderr));
    }
    Ok(serde_json::from_slice(&output.stdout)?)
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
    mujoco: Option<&Value>,
    steps: usize,
) -> Result<()> {
    let before = SimConfig {
        actuator: Actuator::ImplicitMotor,
        limit_rows: LimitRows::Always,
        ccd: true,
        ..base.clone()
    };
    let variants: Vec<(&str, SimConfig)> = vec![
        ("before: motor rows, limit rows, CCD", before.clone()),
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
        ("CCD off", SimConfig { ccd: false, ..before }),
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
    let mujoco_speed = mujoco.and_then(|m| m["steps_per_second"].as_f64());
    println!();
    println!(
        "{:<38} {:>9} {:>9} {:>10} {:>11} {:>11} {:>11}",
        "lever (1 world, 1 thread)", "µs/step", "speedup", "÷ mujoco", "stand Δz", "stand Δxy", "wave q-mj"
    );
    for ((name, config), speed) in variants.iter().zip(&speeds) {
        let f = fidelity(model, config, params, scenario, mujoco)?;
        println!(
            "{name:<38} {:>9.1} {:>8.2}× {:>10} {:>11} {:>11} {:>11}",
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
    let integrator = args
        .iter()
        .position(|a| a == "--mujoco-integrator")
        .and_then(|i| args.get(i + 1))
        .map_or("implicitfast", String::as_str);
    let steps = if quick { 2_000 } else { 20_000 };
    let model = RobotModel::h1();
    let params = standing_params(&model);
    let base = SimConfig::default();
    let scenario = scenarios(&model, base.control_dt());

    let mujoco = match run_mujoco(&base, &params, &scenario, steps, integrator) {
        Ok(v) => Some(v),
        Err(e) => {
            eprintln!("MuJoCo skipped: {e:#}");
            None
        }
    };
    let mujoco_speed = mujoco.as_ref().and_then(|m| m["steps_per_second"].as_f64());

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
    if let (Some(m), Some(v)) = (mujoco_speed, mujoco.as_ref()) {
        println!(
            "mujoco {} ({integrator}) 1 world, 1 thread: {m:>9.0} steps/s ({:.1} µs/step)",
            v["mujoco_version"].as_str().unwrap_or("?"),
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
        let speed = single_world_speed(&model, config, &params, steps / 4)?;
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
