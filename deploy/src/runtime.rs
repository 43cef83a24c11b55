//! The policy loop: every period it reads the robot, takes in the command sources, writes the student's
//! observation exactly as training did, runs the policy, passes its targets through the safety filter and
//! commands the robot; it records the run and measures its timing and tracking.
//!
//! The observation: proprioception, the masked command and the mask from `hover_core::obs::StudentLayout`
//! (the command built from the reference that the command buffer holds, the mask = the active mode's
//! elements that are fresh), the last action, and the proprioception history, pushed after each period
//! with the action of that period, as the training environment does. The joint targets are the training
//! environment's: default pose + `action_scale` · clip(action, ±`action_clip`).

use std::io::{Seek, Write};
use std::time::{Duration, Instant};

use hover_core::command::{CommandLayout as CoreLayout, CommandMask, NamedMode};
use hover_core::kinematics;
use hover_core::metrics::{tracking_metrics, EpisodeRecord, MetricSelection, TrackedFrame};
use hover_core::obs::{projected_gravity, ProprioHistory, StudentInput, StudentLayout};
use hover_core::policy::{ForwardScratch, MlpPolicy, PolicyError};
use hover_core::robot::RobotModel;
use hover_core::state::{MotionFrame, RobotState};
use serde::Serialize;

use crate::clip_player::ClipPlayer;
use crate::command_mode::{runtime_layout, ModeMasks};
use crate::command_source::{CommandBuffer, CommandError, CommandSource};
use crate::mcap_recorder::{McapRecorder, RecorderError};
use crate::reference_command::reference_frame;
use crate::robot_interface::RobotInterface;
use crate::safety::{SafetyConfig, SafetyConfigError, SafetyCounters, SafetyFilter, SafetyInput};
use crate::timeline::Timeline;
use crate::timing::{FixedRateLoop, LoopTimingStats, RunningStats, TickTiming, TimingReport};

#[derive(Debug, thiserror::Error)]
pub enum RuntimeError {
    #[error("the policy takes {found} inputs, the student observation has {expected}")]
    PolicyInput { expected: usize, found: usize },
    #[error("the policy gives {found} actions, the robot has {expected} joints")]
    PolicyOutput { expected: usize, found: usize },
    #[error("policy: {0}")]
    Policy(#[from] PolicyError),
    #[error("command layout: {0}")]
    Command(#[from] CommandError),
    #[error("safety: {0}")]
    Safety(#[from] SafetyConfigError),
    #[error("robot: {0}")]
    Robot(Box<dyn std::error::Error + Send + Sync>),
    #[error("command source: {0}")]
    Source(Box<dyn std::error::Error + Send + Sync>),
    #[error("recording: {0}")]
    Recorder(#[from] RecorderError),
    #[error("runtime config: {field}: {message}")]
    Config { field: &'static str, message: String },
}

/// How the loop runs.
#[derive(Clone, Debug, PartialEq)]
pub struct RuntimeConfig {
    /// Seconds to run (the timeline's end stops the run earlier).
    pub duration: f64,
    /// Control period (s); the backend must step the same.
    pub period: f64,
    /// Wait for real deadlines; otherwise run as fast as possible on simulated time.
    pub realtime: bool,
    /// A command element not updated for this long (s) is masked out.
    pub element_timeout: f64,
    pub action_scale: f64,
    pub action_clip: f64,
    pub safety: SafetyConfig,
    /// The robot has fallen when |projected gravity x| or |y| exceeds this (the training termination's
    /// tilt rule) or its root is lower than `fall_height`.
    pub fall_tilt: f64,
    pub fall_height: f64,
    /// After a fall, put the robot back on the reference (where the backend can, i.e. in simulation)
    /// and go on, so that every segment of a timeline is measured; otherwise the run goes on with the
    /// fallen robot and measures nothing more.
    pub restart_after_fall: bool,
}

impl Default for RuntimeConfig {
    fn default() -> Self {
        RuntimeConfig {
            duration: 60.0,
            period: 0.02,
            realtime: true,
            element_timeout: 0.1,
            action_scale: 0.25,
            action_clip: 100.0,
            // The simulated robot starts standing in the clip's first pose and is tracked from the first
            // period: startup hysteresis would let it fall limp first.
            safety: SafetyConfig {
                recovery_ticks: 1,
                ..SafetyConfig::default()
            },
            fall_tilt: 0.7,
            fall_height: 0.5,
            restart_after_fall: false,
        }
    }
}

/// The tracking of one timeline segment (the paper's metrics over the frames before any fall).
#[derive(Clone, Debug, Serialize)]
pub struct SegmentReport {
    pub mode: NamedMode,
    pub start_s: f64,
    pub end_s: f64,
    /// Frames measured: those while the robot stood.
    pub frames: usize,
    /// Falls within the segment (more than one only with `restart_after_fall`).
    pub falls: usize,
    /// Keypoints the mode tracks; a joint or root mode tracks none, and its errors are over all keypoints.
    pub tracked_keypoints: usize,
    /// E_mpjpe (root-relative) over the tracked keypoints, mm.
    pub mpjpe_mm: f64,
    /// E_g-mpjpe (global) over the tracked keypoints, mm.
    pub g_mpjpe_mm: f64,
    /// Mean absolute joint error over the mode's commanded upper-body joints (all when it commands none).
    pub upper_joint_rad: f64,
    pub lower_joint_rad: f64,
}

/// What a run measured.
#[derive(Clone, Debug, Serialize)]
pub struct RunReport {
    pub realtime: bool,
    pub ticks: u64,
    pub duration_s: f64,
    /// When the robot first fell (loop seconds), if it did.
    pub fell_at_s: Option<f64>,
    /// Every fall (loop seconds); the robot was restarted after each but the last when
    /// `restart_after_fall` was on.
    pub falls_at_s: Vec<f64>,
    pub segments: Vec<SegmentReport>,
    pub timing: TimingReport,
    /// Wall seconds the backend took to take a command (the simulated backend steps physics there).
    pub robot_write_mean_s: f64,
    pub robot_write_max_s: f64,
    pub safety: SafetyCounters,
    pub command_samples_rejected: u64,
    pub observation_errors: u64,
}

/// Where the loop's time comes from.
pub enum LoopClock {
    /// Tick k is at k · period; no waiting.
    Simulated,
    /// Real deadlines.
    Wall(FixedRateLoop),
}

impl LoopClock {
    /// The clock `config` asks for, started now.
    pub fn for_config(config: &RuntimeConfig) -> LoopClock {
        if config.realtime {
            // Busy-wait the last 200 µs before a deadline: wake-ups then do not depend on timer slack.
            LoopClock::Wall(FixedRateLoop::new(
                Duration::from_secs_f64(config.period),
                Duration::from_micros(200),
            ))
        } else {
            LoopClock::Simulated
        }
    }

    /// The instant the wall clock counts from, if it is one.
    pub fn start(&self) -> Option<Instant> {
        match self {
            LoopClock::Simulated => None,
            LoopClock::Wall(l) => Some(l.start()),
        }
    }
}

/// The policy and everything fixed during a run.
pub struct Runtime {
    model: RobotModel,
    student: StudentLayout,
    command: CoreLayout,
    masks: ModeMasks,
    policy: MlpPolicy,
    config: RuntimeConfig,
}

struct SegmentFrames {
    mode: NamedMode,
    start: f64,
    end: f64,
    frames: Vec<TrackedFrame>,
    falls: usize,
}

impl Runtime {
    /// Checks the policy against the student layout of `model` and the configuration's ranges.
    pub fn new(model: &RobotModel, policy: MlpPolicy, config: RuntimeConfig) -> Result<Runtime, RuntimeError> {
        let student = StudentLayout::new(model);
        if policy.input_size() != student.student.len() {
            return Err(RuntimeError::PolicyInput {
                expected: student.student.len(),
                found: policy.input_size(),
            });
        }
        if policy.output_size() != model.num_joints() {
            return Err(RuntimeError::PolicyOutput {
                expected: model.num_joints(),
                found: policy.output_size(),
            });
        }
        let positive = [
            ("duration", config.duration),
            ("period", config.period),
            ("element_timeout", config.element_timeout),
            ("action_clip", config.action_clip),
        ];
        for (field, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(RuntimeError::Config {
                    field,
                    message: format!("must be a positive number, got {value}"),
                });
            }
        }
        if !config.action_scale.is_finite() {
            return Err(RuntimeError::Config {
                field: "action_scale",
                message: format!("must be finite, got {}", config.action_scale),
            });
        }
        SafetyFilter::new(model, config.safety.clone())?;
        let command = student.command.clone();
        Ok(Runtime {
            masks: ModeMasks::for_layout(&command)?,
            model: model.clone(),
            student,
            command,
            policy,
            config,
        })
    }

    pub fn config(&self) -> &RuntimeConfig {
        &self.config
    }

    pub fn command_layout(&self) -> &CoreLayout {
        &self.command
    }

    /// The element mask of every mode over the command layout.
    pub fn masks(&self) -> &ModeMasks {
        &self.masks
    }

    /// Runs the loop until the duration or the timeline's end. `evaluation` is the reference the
    /// tracking is measured against (the clip being played back), if there is one.
    pub fn run<R, S, W>(
        &self,
        robot: &mut R,
        source: &mut S,
        timeline: &Timeline,
        mut recorder: Option<&mut McapRecorder<W>>,
        mut evaluation: Option<&mut ClipPlayer>,
        mut clock: LoopClock,
    ) -> Result<RunReport, RuntimeError>
    where
        R: RobotInterface,
        S: CommandSource,
        W: Write + Seek,
    {
        let model = &self.model;
        let config = &self.config;
        let nj = model.num_joints();
        let mut filter = SafetyFilter::new(model, config.safety.clone())?;
        let mut buffer = CommandBuffer::new(runtime_layout(&self.command)?, config.element_timeout)?;
        let mut history: ProprioHistory = self.student.new_history();
        let mut proprio = vec![0.0f32; self.student.proprioception.len()];
        let mut observation = vec![0.0f32; self.student.student.len()];
        let mut action = vec![0.0f32; nj];
        let mut last_action = vec![0.0f32; nj];
        let mut targets = vec![0.0f64; nj];
        let mut scratch = ForwardScratch::default();
        let mut samples = Vec::new();
        let mut timing = LoopTimingStats::new(config.period);
        let mut robot_write = RunningStats::default();
        let mut rejected = 0u64;
        let mut observation_errors = 0u64;
        let mut falls: Vec<f64> = Vec::new();
        // Fallen and not restarted: nothing more is measured.
        let mut down = false;
        let mut restarted = false;
        let mut segments: Vec<SegmentFrames> = Vec::new();

        let end = timeline.end().map_or(config.duration, |e| e.min(config.duration));
        let ticks = (end / config.period).round().max(1.0) as u64;
        let mut tick = 0u64;
        while tick < ticks {
            let (index, now, lateness, missed) = match &mut clock {
                LoopClock::Simulated => (tick, tick as f64 * config.period, 0.0, 0),
                LoopClock::Wall(l) => {
                    let wake = l.wait();
                    let lateness = wake.woke_at.saturating_duration_since(wake.deadline).as_secs_f64();
                    (wake.index, l.seconds_at(wake.woke_at), lateness, wake.missed)
                }
            };
            if index >= ticks {
                break;
            }
            let Some(mode) = timeline.mode_at(now) else {
                break;
            };
            let started = Instant::now();
            let sample = robot.read_state().map_err(|e| RuntimeError::Robot(Box::new(e)))?;

            // History: the training environment pushes (proprioception of the new state, the action that
            // led to it) after each step and fills it with the first state at reset.
            let proprio_ok = self.student.write_proprioception(&sample.state, &mut proprio).is_ok();
            if proprio_ok {
                let pushed = if tick == 0 || restarted {
                    history.fill(&proprio, &last_action)
                } else {
                    history.push(&proprio, &last_action)
                };
                pushed.expect("history frames have the layout's sizes");
            }

            samples.clear();
            source
                .poll(now, &mut samples)
                .map_err(|e| RuntimeError::Source(Box::new(e)))?;
            for s in &samples {
                if buffer.apply(s).is_err() {
                    rejected += 1;
                }
            }
            let masked = buffer.masked_command(now, self.masks.mask(mode));
            let reference = reference_frame(&self.command, &masked.values, &sample.state);
            let mask = CommandMask::from_bits(masked.mask.clone());

            let input = StudentInput {
                robot: &sample.state,
                reference: &reference,
                mask: &mask,
                last_action: &last_action,
                history: &history,
            };
            let observed = proprio_ok && self.student.write_student(&input, &mut observation).is_ok();
            let inference_started = Instant::now();
            let acted = observed
                && self
                    .policy
                    .forward_into(&observation, 1, &mut action, &mut scratch)
                    .is_ok()
                && action.iter().all(|a| a.is_finite());
            let inference = inference_started.elapsed().as_secs_f64();
            if !observed {
                observation_errors += 1;
            }
            let policy_targets: &[f64] = if acted {
                let clip = config.action_clip as f32;
                for a in action.iter_mut() {
                    *a = a.clamp(-clip, clip);
                }
                for ((t, joint), a) in targets.iter_mut().zip(&model.joints).zip(&action) {
                    *t = joint.default_position + config.action_scale * f64::from(*a);
                }
                last_action.copy_from_slice(&action);
                &targets
            } else {
                // An unusable output: the filter holds or damps, and the history keeps the last good action.
                &[]
            };
            let command = filter.filter(&SafetyInput {
                now,
                state: &sample,
                command_timestamp: masked.newest_update,
                policy_targets,
            });
            let work = started.elapsed().as_secs_f64();
            let write_started = Instant::now();
            robot
                .write_command(&command)
                .map_err(|e| RuntimeError::Robot(Box::new(e)))?;
            robot_write.push(write_started.elapsed().as_secs_f64());
            timing.record(TickTiming {
                start: now,
                lateness,
                inference,
                work,
                missed_deadlines: missed,
            });

            restarted = false;
            let fell = !down && self.fallen(&sample.state);
            if fell {
                falls.push(now);
                down = true;
            }
            let evaluated = evaluation.as_deref_mut().map(|player| player.frame_at(now).clone());
            if let Some(reference) = &evaluated {
                // Every segment is reported; frames while the robot is down do not count.
                let segment = self.segment_for(&mut segments, timeline, now, end);
                if fell {
                    segment.falls += 1;
                } else if !down {
                    segment.frames.push(self.tracked_frame(&sample.state, reference));
                }
                if fell && config.restart_after_fall {
                    let state = reference.robot_state();
                    if robot.restart(&state).map_err(|e| RuntimeError::Robot(Box::new(e)))? {
                        down = false;
                        restarted = true;
                        last_action.fill(0.0);
                    }
                }
            }
            if let Some(recorder) = recorder.as_deref_mut() {
                recorder.record_state(now, &sample.state, robot.efforts())?;
                let shown = evaluated.as_ref().unwrap_or(&reference);
                let keypoint_bits = &masked.mask[self.command.keypoint_elements()];
                recorder.record_reference(now, &shown.keypoint_positions, Some(keypoint_bits))?;
                recorder.record_mask(now, Some(mode), &masked.mask)?;
            }
            tick = index + 1;
        }
        let timing = timing.report();
        Ok(RunReport {
            realtime: config.realtime,
            ticks: timing.ticks,
            duration_s: timing.ticks as f64 * config.period,
            fell_at_s: falls.first().copied(),
            falls_at_s: falls,
            segments: segments.iter().map(|s| self.segment_report(s)).collect(),
            timing,
            robot_write_mean_s: robot_write.mean(),
            robot_write_max_s: robot_write.max(),
            safety: filter.counters().clone(),
            command_samples_rejected: rejected,
            observation_errors,
        })
    }

    fn fallen(&self, state: &RobotState) -> bool {
        let g = projected_gravity(state.root.rotation);
        !state.is_finite()
            || g.x.abs() > self.config.fall_tilt
            || g.y.abs() > self.config.fall_tilt
            || state.root.translation.z < self.config.fall_height
    }

    fn segment_for<'s>(
        &self,
        segments: &'s mut Vec<SegmentFrames>,
        timeline: &Timeline,
        now: f64,
        run_end: f64,
    ) -> &'s mut SegmentFrames {
        let all = timeline.segments();
        let index = all.partition_point(|s| s.start <= now).saturating_sub(1);
        let start = all[index].start;
        if segments.last().is_none_or(|s| s.start != start) {
            let end = all.get(index + 1).map_or(run_end, |next| next.start.min(run_end));
            segments.push(SegmentFrames {
                mode: all[index].mode,
                start,
                end,
                frames: Vec::new(),
                falls: 0,
            });
        }
        segments.last_mut().expect("just pushed")
    }

    fn tracked_frame(&self, robot: &RobotState, reference: &MotionFrame) -> TrackedFrame {
        let poses = kinematics::body_poses(&self.model, &robot.root, &robot.q);
        TrackedFrame {
            robot_root: robot.root,
            reference_root: reference.root,
            robot_keypoints: kinematics::keypoint_positions(&self.model, &poses),
            reference_keypoints: reference.keypoint_positions.clone(),
            robot_q: robot.q.clone(),
            reference_q: reference.q.clone(),
            robot_root_velocity: robot.root_twist.linear,
            reference_root_velocity: reference.root_twist.linear,
        }
    }

    fn segment_report(&self, segment: &SegmentFrames) -> SegmentReport {
        let mask = self.masks.mask(segment.mode);
        let layout = &self.command;
        let on = |range: std::ops::Range<usize>| -> Vec<usize> { range.filter(|&i| mask[i]).collect() };
        let tracked: Vec<usize> = on(layout.keypoint_elements())
            .into_iter()
            .map(|i| layout.elements[i].index)
            .collect();
        let joints_of = |lower: bool| -> Vec<usize> {
            let commanded: Vec<usize> = on(layout.joint_elements())
                .into_iter()
                .map(|i| layout.elements[i].index)
                .filter(|&j| self.model.joints[j].lower_body == lower)
                .collect();
            if commanded.is_empty() {
                (0..self.model.num_joints())
                    .filter(|&j| self.model.joints[j].lower_body == lower)
                    .collect()
            } else {
                commanded
            }
        };
        let selection = MetricSelection {
            keypoints: if tracked.is_empty() {
                (0..layout.num_keypoints).collect()
            } else {
                tracked.clone()
            },
            upper_joints: joints_of(false),
            lower_joints: joints_of(true),
        };
        let episode = EpisodeRecord {
            frames: segment.frames.clone(),
            survived: true,
        };
        let metrics = tracking_metrics(&[&episode], &selection);
        SegmentReport {
            mode: segment.mode,
            start_s: segment.start,
            end_s: segment.end,
            frames: segment.frames.len(),
            falls: segment.falls,
            tracked_keypoints: tracked.len(),
            mpjpe_mm: metrics.mpjpe_mm,
            g_mpjpe_mm: metrics.g_mpjpe_mm,
            upper_joint_rad: metrics.upper_joint_rad,
            lower_joint_rad: metrics.lower_joint_rad,
        }
    }
}
