//! PPO update throughput with the real H1 network sizes against the same update in PyTorch, and the
//! pure-Rust acting forward pass against tch.
//!
//! `cargo run --release -p hover-learner --example ppo_throughput -- [--envs 256] [--steps 24]
//!  [--iterations 2] [--threads 0] [--device auto|cpu|cuda] [--forward-batch 1024]`
//!
//! The PyTorch side is `learner/bench/ppo_torch.py`, run with `python3` (set PYTHON to override) and the
//! environment of `scripts/setup-libtorch.sh` so that it imports the same torch that tch links.

use std::process::Command;
use std::time::Instant;

use anyhow::{bail, Context, Result};
use hover_core::policy::{ForwardScratch, MlpPolicy};
use hover_learner::{DeviceChoice, PpoConfig, PpoDims, PpoLearner, RolloutBatch};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

struct Options {
    envs: usize,
    steps: usize,
    iterations: usize,
    threads: usize,
    device: DeviceChoice,
    forward_batch: usize,
}

fn parse_options() -> Result<Options> {
    let mut options = Options {
        envs: 256,
        steps: 24,
        iterations: 2,
        threads: 0,
        device: DeviceChoice::Auto,
        forward_batch: 1024,
    };
    let mut args = std::env::args().skip(1);
    while let Some(flag) = args.next() {
        let value = args.next().with_context(|| format!("{flag} needs a value"))?;
        match flag.as_str() {
            "--envs" => options.envs = value.parse()?,
            "--steps" => options.steps = value.parse()?,
            "--iterations" => options.iterations = value.parse()?,
            "--threads" => options.threads = value.parse()?,
            "--forward-batch" => options.forward_batch = value.parse()?,
            "--device" => {
                options.device = match value.as_str() {
                    "auto" => DeviceChoice::Auto,
                    "cpu" => DeviceChoice::Cpu,
                    "cuda" => DeviceChoice::Cuda,
                    other => bail!("unknown device {other}"),
                }
            }
            other => bail!("unknown flag {other}"),
        }
    }
    Ok(options)
}

const DIMS: PpoDims = PpoDims {
    observations: 913,
    critic_observations: 1000,
    actions: 19,
};

fn uniform(rng: &mut ChaCha8Rng, len: usize, low: f32, high: f32) -> Vec<f32> {
    (0..len).map(|_| rng.random_range(low..high)).collect()
}

fn rollout(learner: &mut PpoLearner, options: &Options, rng: &mut ChaCha8Rng) -> Result<RolloutBatch> {
    let samples = options.envs * options.steps;
    let observations = uniform(rng, samples * DIMS.observations, -2.0, 3.0);
    let critic_observations = uniform(rng, samples * DIMS.critic_observations, -1.0, 1.0);
    let sample = learner.act(&observations, &critic_observations, samples)?;
    Ok(RolloutBatch {
        steps: options.steps,
        envs: options.envs,
        rewards: sample
            .actions
            .chunks_exact(DIMS.actions)
            .map(|a| -a.iter().map(|x| x * x).sum::<f32>())
            .collect(),
        observations,
        critic_observations,
        actions: sample.actions,
        log_probs: sample.log_probs,
        action_means: sample.action_means,
        action_stds: sample.action_stds,
        final_values: sample.values.clone(),
        last_values: sample.values[(options.steps - 1) * options.envs..].to_vec(),
        values: sample.values,
        terminated: (0..samples).map(|_| rng.random_bool(0.1)).collect(),
        truncated: (0..samples).map(|_| rng.random_bool(0.1)).collect(),
    })
}

fn rust_update_throughput(learner: &mut PpoLearner, options: &Options) -> Result<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let batch = rollout(learner, options, &mut rng)?;
    learner.update(&batch)?; // warm-up
    let start = Instant::now();
    for _ in 0..options.iterations {
        learner.update(&batch)?;
    }
    if let tch::Device::Cuda(index) = learner.device() {
        tch::Cuda::synchronize(index as i64);
    }
    Ok((batch.samples() * options.iterations) as f64 / start.elapsed().as_secs_f64())
}

fn torch_update_throughput(options: &Options, device: tch::Device) -> Result<f64> {
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/bench/ppo_torch.py");
    let python = std::env::var("PYTHON").unwrap_or_else(|_| "python3".to_owned());
    let device = if device.is_cuda() { "cuda" } else { "cpu" };
    let output = Command::new(&python)
        .arg(script)
        .args([
            "--envs",
            &options.envs.to_string(),
            "--steps",
            &options.steps.to_string(),
        ])
        .args([
            "--iterations",
            &options.iterations.to_string(),
            "--threads",
            &options.threads.to_string(),
        ])
        .args(["--device", device])
        .output()
        .with_context(|| format!("running {python} {script}"))?;
    if !output.status.success() {
        bail!(
            "{script} failed (is torch importable? run eval \"$(scripts/setup-libtorch.sh)\"): {}",
            String::from_utf8_lossy(&output.stderr)
        );
    }
    let stdout = String::from_utf8_lossy(&output.stdout);
    let report: serde_json::Value = serde_json::from_str(stdout.trim()).with_context(|| format!("parsing {stdout}"))?;
    eprintln!("pytorch report: {report}");
    report["samples_per_second"]
        .as_f64()
        .context("samples_per_second missing")
}

/// Observations per second of repeated forward passes over `batch` rows.
fn forward_throughput(batch: usize, mut forward: impl FnMut() -> Result<()>) -> Result<f64> {
    forward()?;
    let start = Instant::now();
    let mut repetitions = 0usize;
    while start.elapsed().as_secs_f64() < 1.0 {
        forward()?;
        repetitions += 1;
    }
    Ok((repetitions * batch) as f64 / start.elapsed().as_secs_f64())
}

fn main() -> Result<()> {
    let options = parse_options()?;
    if options.threads > 0 {
        tch::set_num_threads(options.threads as i32);
    }
    let config = PpoConfig {
        device: options.device,
        ..PpoConfig::default()
    };
    let mut learner = PpoLearner::new(config, DIMS)?;
    let samples = options.envs * options.steps;
    println!(
        "PPO update: obs {} critic {} actions {}, MLP [512, 256, 128] ELU, {} envs × {} steps = {samples} samples, \
         5 epochs × 4 minibatches, device {:?}, torch threads {}",
        DIMS.observations,
        DIMS.critic_observations,
        DIMS.actions,
        options.envs,
        options.steps,
        learner.device(),
        tch::get_num_threads()
    );
    let rust = rust_update_throughput(&mut learner, &options)?;
    let torch = torch_update_throughput(&options, learner.device())?;
    println!("hover-learner (tch): {rust:>12.0} samples/s");
    println!("PyTorch reference:   {torch:>12.0} samples/s");
    println!("ratio hover/PyTorch: {:.3}", rust / torch);

    let policy = MlpPolicy::from_safetensors(&learner.export_acting_policy()?)?;
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for batch in [options.forward_batch, 1] {
        let observations = uniform(&mut rng, batch * DIMS.observations, -2.0, 3.0);
        let mut out = vec![0.0; batch * DIMS.actions];
        let mut scratch = ForwardScratch::default();
        let pure = forward_throughput(batch, || {
            Ok(policy.forward_into(&observations, batch, &mut out, &mut scratch)?)
        })?;
        let with_tch = forward_throughput(batch, || {
            learner.mean_actions(&observations, batch)?;
            Ok(())
        })?;
        println!(
            "acting forward 913→19, batch {batch}: pure Rust (1 thread) {pure:>10.0} obs/s, tch ({:?}, {} threads) \
             {with_tch:>10.0} obs/s, ratio {:.3}",
            learner.device(),
            tch::get_num_threads(),
            pure / with_tch
        );
    }
    Ok(())
}
