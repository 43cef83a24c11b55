//! Writes a student-shaped policy with seeded random weights, for trying `hover-deploy run` and `export`
//! without a trained run: `cargo run -p hover-deploy --example random_student_policy -- OUT.safetensors`.
//! Its weights are small, so its joint targets stay near the default pose.

use anyhow::{Context, Result};
use hover_core::obs::StudentLayout;
use hover_core::policy::{DenseWeights, PolicyWeights};
use hover_core::robot::RobotModel;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn main() -> Result<()> {
    let out = std::env::args()
        .nth(1)
        .context("usage: random_student_policy OUT.safetensors")?;
    let model = RobotModel::h1();
    let inputs = StudentLayout::new(&model).student.len();
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let widths = [inputs, 256, 128, model.num_joints()];
    let layers = widths
        .windows(2)
        .map(|w| {
            let bound = 0.05 / (w[0] as f32).sqrt();
            DenseWeights {
                inputs: w[0],
                outputs: w[1],
                weight: (0..w[0] * w[1]).map(|_| rng.random_range(-bound..bound)).collect(),
                bias: vec![0.0; w[1]],
            }
        })
        .collect();
    let weights = PolicyWeights {
        layers,
        normalizer_mean: vec![0.0; inputs],
        normalizer_var: vec![1.0; inputs],
        obs_clip: 5.0,
        obs_epsilon: 1e-8,
        log_std: None,
    };
    std::fs::write(&out, weights.to_safetensors()?).with_context(|| format!("writing {out}"))?;
    println!("wrote {out}: {inputs} → 256 → 128 → {}", model.num_joints());
    Ok(())
}
