//! Playing clips once, in parallel: one environment per play, each started at its clip's beginning
//! under its mask, stepped with the policy's mean action and recorded frame by frame until it fails or
//! its clip (or the time cap) ends.

use hover_core::command::CommandMask;
use hover_core::kinematics;
use hover_core::metrics::{EpisodeRecord, TrackedFrame};
use hover_core::policy::{ForwardScratch, MlpPolicy};
use hover_core::robot::RobotModel;

use crate::env::{EndReason, VecEnv};

use super::{EvalError, PolicyInput};

/// One clip to play under one mask, with an optional switch to another mask after `switch.0` steps.
pub(crate) struct Play {
    pub clip: usize,
    pub mask: CommandMask,
    pub switch: Option<(u32, CommandMask)>,
    /// Policy steps the clip lasts (or the cap allows).
    pub steps: u32,
}

/// A played clip: its frames, how it ended, and the frame at which the switch took effect.
pub(crate) struct Played {
    pub record: EpisodeRecord,
    pub end: EndReason,
    pub switch_frame: Option<usize>,
}

/// Plays `plays` in `env` (one environment each) with `policy` reading `input`.
pub(crate) fn play_all(
    env: &mut VecEnv,
    policy: &MlpPolicy,
    input: PolicyInput,
    plays: &[Play],
) -> Result<Vec<Played>, EvalError> {
    debug_assert_eq!(env.num_envs(), plays.len());
    for (i, play) in plays.iter().enumerate() {
        env.begin_episode(i, play.clip, 0.0, play.mask.clone())?;
    }
    let mut played: Vec<Played> = plays
        .iter()
        .map(|_| Played {
            record: EpisodeRecord {
                frames: Vec::new(),
                survived: false,
            },
            end: EndReason::Running,
            switch_frame: None,
        })
        .collect();
    let mut actions = vec![0.0; env.num_envs() * env.num_actions()];
    let mut scratch = ForwardScratch::default();
    let mut step = 0u32;
    while played.iter().any(|p| p.end == EndReason::Running) {
        for (i, (play, p)) in plays.iter().zip(&mut played).enumerate() {
            if p.end != EndReason::Running {
                continue;
            }
            if let Some((at, mask)) = &play.switch {
                if *at == step {
                    env.switch_mask(i, mask.clone())?;
                    p.switch_frame = Some(p.record.frames.len());
                }
            }
            p.record.frames.push(tracked_frame(env, i));
        }
        let observations = match input {
            PolicyInput::Teacher => &env.buffers().teacher,
            PolicyInput::Student => &env.buffers().student,
        };
        policy.forward_into(observations, env.num_envs(), &mut actions, &mut scratch)?;
        let active: Vec<bool> = played.iter().map(|p| p.end == EndReason::Running).collect();
        let out = env.step_active(&actions, &active)?;
        step += 1;
        for (i, stats) in &out.finished {
            let p = &mut played[*i];
            if p.end == EndReason::Running {
                p.end = stats.reason;
                p.record.survived = stats.survived();
            }
        }
        for (play, p) in plays.iter().zip(&mut played) {
            if p.end == EndReason::Running && step >= play.steps {
                p.end = EndReason::MotionEnd;
                p.record.survived = true;
            }
        }
    }
    Ok(played)
}

/// The robot and its reference in environment `env` now.
fn tracked_frame(env: &VecEnv, index: usize) -> TrackedFrame {
    let model: &RobotModel = env.model();
    let robot = env.robot_state(index);
    let reference = env.reference(index);
    let poses = kinematics::body_poses(model, &robot.root, &robot.q);
    TrackedFrame {
        robot_root: robot.root,
        reference_root: reference.root,
        robot_keypoints: kinematics::keypoint_positions(model, &poses),
        reference_keypoints: reference.keypoint_positions.clone(),
        robot_q: robot.q.clone(),
        reference_q: reference.q.clone(),
        robot_root_velocity: robot.root_twist.linear,
        reference_root_velocity: reference.root_twist.linear,
    }
}

/// The name an outcome is reported by.
pub(crate) fn end_name(reason: EndReason) -> &'static str {
    match reason {
        EndReason::Running => "running",
        EndReason::Tilt => "tilt",
        EndReason::UndesiredContact => "undesired_contact",
        EndReason::TooFar => "too_far",
        EndReason::MotionEnd => "motion_end",
        EndReason::Timeout => "timeout",
        EndReason::NonFinite => "non_finite",
    }
}
