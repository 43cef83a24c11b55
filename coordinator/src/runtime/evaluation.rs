//! The run's evaluation phase, kept small: the distilled student plays back the reference motions with
//! its deterministic (mean) action, and survival and E_mpjpe are computed with `hover_core::metrics`.
//! The full per-mode evaluator replaces this; its input (a student checkpoint) and its output (a JSON
//! report stored as the evaluation phase's checkpoint) stay the same.

use hover_actor::env::{ObservationSet, VecEnv};
use hover_actor::role::RolloutConfig;
use hover_core::kinematics::{body_poses, keypoint_positions};
use hover_core::metrics::{tracking_metrics, EpisodeRecord, MetricSelection, TrackedFrame, TrackingMetrics};
use hover_core::policy::MlpPolicy;
use hover_core::robot::RobotModel;
use serde::Serialize;

use super::RuntimeError;

/// File name of the report inside the evaluation checkpoint and the run directory.
pub const EVALUATION_FILE: &str = "evaluation.json";

#[derive(Clone, Debug, Serialize)]
pub struct EvaluationReport {
    /// Store id of the evaluated student checkpoint.
    pub checkpoint: String,
    pub policy_steps: usize,
    pub environments: usize,
    pub metrics: TrackingMetrics,
}

fn frame(model: &RobotModel, env: &VecEnv, index: usize) -> TrackedFrame {
    let robot = env.robot_state(index);
    let reference = env.reference(index);
    TrackedFrame {
        robot_root: robot.root,
        reference_root: reference.root,
        robot_keypoints: keypoint_positions(model, &body_poses(model, &robot.root, &robot.q)),
        reference_keypoints: reference.keypoint_positions.clone(),
        robot_q: robot.q.clone(),
        reference_q: reference.q.clone(),
        robot_root_velocity: robot.root_twist.linear,
        reference_root_velocity: reference.root_twist.linear,
    }
}

/// Plays `policy` (a student) for `steps` policy steps in every environment of the run config `config_toml`.
pub fn evaluate_student(
    config_toml: &str,
    policy_bytes: &[u8],
    checkpoint: &str,
    steps: usize,
    environments: usize,
) -> Result<EvaluationReport, RuntimeError> {
    let error = |e: String| RuntimeError::Evaluation(e);
    let config = RolloutConfig::from_toml(config_toml).map_err(|e| error(e.to_string()))?;
    let policy = MlpPolicy::from_safetensors(policy_bytes).map_err(|e| error(format!("{checkpoint}: {e}")))?;
    let model = RobotModel::h1();
    let mut env_config = config.env.clone();
    env_config.num_envs = environments.max(1);
    env_config.observations = ObservationSet {
        teacher: false,
        critic: false,
        student: true,
    };
    env_config.track_masked_keypoints_only = true;
    let motions = config.motions.load(&model).map_err(|e| error(e.to_string()))?;
    let mut env = VecEnv::new(&model, &env_config, motions).map_err(|e| error(e.to_string()))?;
    let n = env.num_envs();
    let mut running: Vec<Vec<TrackedFrame>> = (0..n).map(|i| vec![frame(&model, &env, i)]).collect();
    let mut episodes = Vec::new();
    for _ in 0..steps {
        let actions = policy
            .forward(&env.buffers().student, n)
            .map_err(|e| error(format!("policy: {e}")))?;
        let out = env.step(&actions).map_err(|e| error(e.to_string()))?;
        let finished: Vec<(usize, bool)> = out.finished.iter().map(|(i, s)| (*i, s.survived())).collect();
        for (index, survived) in finished {
            episodes.push(EpisodeRecord {
                frames: std::mem::take(&mut running[index]),
                survived,
            });
        }
        for (index, frames) in running.iter_mut().enumerate() {
            frames.push(frame(&model, &env, index));
        }
    }
    // Episodes still running at the end count as survived so far.
    episodes.extend(
        running
            .into_iter()
            .filter(|f| f.len() > 1)
            .map(|frames| EpisodeRecord { frames, survived: true }),
    );
    let selection = MetricSelection {
        keypoints: (0..model.keypoints.len()).collect(),
        upper_joints: model
            .joints
            .iter()
            .enumerate()
            .filter(|(_, j)| !j.lower_body)
            .map(|(i, _)| i)
            .collect(),
        lower_joints: model
            .joints
            .iter()
            .enumerate()
            .filter(|(_, j)| j.lower_body)
            .map(|(i, _)| i)
            .collect(),
    };
    let records: Vec<&EpisodeRecord> = episodes.iter().collect();
    Ok(EvaluationReport {
        checkpoint: checkpoint.to_string(),
        policy_steps: steps,
        environments: n,
        metrics: tracking_metrics(&records, &selection),
    })
}
