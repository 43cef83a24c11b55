//! The evaluation entry points: a policy, a motion library and a config in, results out.

use std::sync::Arc;

use hover_core::command::{CommandLayout, CommandMask, MaskConfig, MaskSamplerConfig, ModeSwitch, NamedMode};
use hover_core::metrics::{all_and_surviving, MetricSelection};
use hover_core::motion::MotionLibrary;
use hover_core::obs::{StudentLayout, TeacherLayout};
use hover_core::policy::MlpPolicy;
use hover_core::randomization::RandomizationConfig;
use hover_core::robot::RobotModel;
use hover_core::termination::DistanceRule;

use crate::env::{EnvConfig, EnvError, ObservationSet, VecEnv};

use super::play::{end_name, play_all, Play, Played};
use super::results::{EpisodeOutcome, EvalResults, MetricSet, ModeEvaluation, SeedEvaluation, Spread};
use super::switch::switch_evaluation;
use super::{EvalConfig, EvalError, PolicyInput};

/// The modes of the paper's Tables III and IV, in their order.
pub fn table_modes() -> [NamedMode; 8] {
    [
        NamedMode::ExBody,
        NamedMode::HumanPlus,
        NamedMode::H2o,
        NamedMode::OmniH2o,
        NamedMode::LeftHand,
        NamedMode::RightHand,
        NamedMode::TwoHands,
        NamedMode::Head,
    ]
}

/// Evaluates a published acting policy (`hover_core::policy` safetensors bytes); see [`evaluate`].
pub fn evaluate_policy_bytes(
    label: &str,
    policy: &[u8],
    model: &RobotModel,
    motions: Arc<MotionLibrary>,
    config: &EvalConfig,
) -> Result<EvalResults, EvalError> {
    evaluate(label, &MlpPolicy::from_safetensors(policy)?, model, motions, config)
}

/// Plays every clip of `motions` once per mode of `config` (once in all for a policy on the teacher
/// observation, the oracle) and per seed, plus the scripted switches for a student, and computes the
/// paper's metrics. Which observation the policy reads is told by its input width.
pub fn evaluate(
    label: &str,
    policy: &MlpPolicy,
    model: &RobotModel,
    motions: Arc<MotionLibrary>,
    config: &EvalConfig,
) -> Result<EvalResults, EvalError> {
    config.validate()?;
    if motions.is_empty() {
        return Err(EnvError::NoMotions.into());
    }
    let input = policy_input(policy, model)?;
    let layout = CommandLayout::new(model);
    let targets = targets(input, config, &layout)?;
    let control_dt = config.env.sim.control_dt();
    let clip_steps: Vec<u32> = motions
        .clips()
        .iter()
        .map(|c| {
            let seconds = config
                .max_clip_seconds
                .map_or(c.duration(), |cap| cap.min(c.duration()));
            ((seconds / control_dt).ceil() as u32).max(1)
        })
        .collect();
    let switches = match input {
        PolicyInput::Teacher => Vec::new(),
        PolicyInput::Student => config.switches.clone(),
    };

    let mut plays = Vec::new();
    for target in &targets {
        for (clip, &steps) in clip_steps.iter().enumerate() {
            plays.push(Play {
                clip,
                mask: target.mask.clone(),
                switch: None,
                steps,
            });
        }
    }
    let switch_masks = switches
        .iter()
        .map(|s| Ok((s.from.mask(&layout)?, s.to.mask(&layout)?)))
        .collect::<Result<Vec<_>, EvalError>>()?;
    for (script, (from, to)) in switches.iter().zip(&switch_masks) {
        for (clip, &steps) in clip_steps.iter().enumerate() {
            let at = ((f64::from(steps) * script.at_fraction).round() as u32).clamp(1, steps.saturating_sub(1).max(1));
            plays.push(Play {
                clip,
                mask: from.clone(),
                switch: Some((at, to.clone())),
                steps,
            });
        }
    }

    let longest_s = f64::from(clip_steps.iter().copied().max().unwrap_or(1)) * control_dt;
    let clips = motions.len();
    let mut per_target: Vec<Vec<SeedEvaluation>> = vec![Vec::new(); targets.len()];
    let mut per_switch: Vec<Vec<Vec<Played>>> = (0..switches.len()).map(|_| Vec::new()).collect();
    for &seed in &config.seeds {
        let mut played = Vec::with_capacity(plays.len());
        for batch in plays.chunks(config.max_envs) {
            let env_config = eval_env_config(config, seed, batch.len(), input, longest_s);
            let mut env = VecEnv::new(model, &env_config, motions.clone())?;
            played.extend(play_all(&mut env, policy, input, batch)?);
        }
        let mut played = played.into_iter();
        for (t, target) in targets.iter().enumerate() {
            let mode_played: Vec<Played> = played.by_ref().take(clips).collect();
            per_target[t].push(seed_evaluation(seed, target, &mode_played, &motions, model));
        }
        for runs in per_switch.iter_mut() {
            runs.push(played.by_ref().take(clips).collect());
        }
    }

    let modes = targets
        .iter()
        .zip(per_target)
        .map(|(target, seeds)| ModeEvaluation {
            mode: target.name.clone(),
            tracked_keypoints: target
                .tracked
                .iter()
                .map(|&k| model.keypoints[k].name.clone())
                .collect(),
            summary: Spread::over(&seeds.iter().map(|s| &s.metrics).collect::<Vec<_>>()),
            seeds,
        })
        .collect();
    let window = ((config.switch_window_s / control_dt).round() as usize).max(1);
    let all_keypoints = selection(model, (0..model.num_keypoints()).collect());
    // The switch plays follow the mode plays, one block of `clips` per script.
    let switch_plays = plays[targets.len() * clips..].chunks(clips);
    let switches = switches
        .iter()
        .zip(&per_switch)
        .zip(switch_plays)
        .map(|((script, runs), script_plays)| {
            switch_evaluation(
                script,
                &config.seeds,
                runs,
                script_plays,
                window,
                config.switch_window_s,
                &all_keypoints,
            )
        })
        .collect();
    Ok(EvalResults {
        label: label.to_string(),
        policy_input: input,
        clips: motions.clips().iter().map(|c| c.name.clone()).collect(),
        seeds: config.seeds.clone(),
        randomized: config.randomize,
        max_clip_seconds: config.max_clip_seconds,
        modes,
        switches,
    })
}

/// What one row of the tables evaluates: a name, the mask, and the keypoints it commands.
struct Target {
    name: String,
    mask: CommandMask,
    tracked: Vec<usize>,
}

fn targets(input: PolicyInput, config: &EvalConfig, layout: &CommandLayout) -> Result<Vec<Target>, EvalError> {
    let tracked = |mask: &CommandMask| -> Vec<usize> {
        layout
            .keypoint_elements()
            .filter(|&e| mask.get(e))
            .map(|e| layout.elements[e].index)
            .collect()
    };
    match input {
        PolicyInput::Teacher => {
            let mask = CommandMask::all(layout.num_elements());
            Ok(vec![Target {
                name: "oracle".into(),
                tracked: tracked(&mask),
                mask,
            }])
        }
        PolicyInput::Student => {
            // A unit of a split evaluation may hold one switch and no mode.
            if config.modes.is_empty() && config.switches.is_empty() {
                return Err(EvalError::Config {
                    field: "modes",
                    message: "a student needs at least one mode or switch".into(),
                });
            }
            config
                .modes
                .iter()
                .map(|mode| {
                    let mask = mode.mask(layout)?;
                    Ok(Target {
                        name: mode.name().into(),
                        tracked: tracked(&mask),
                        mask,
                    })
                })
                .collect()
        }
    }
}

/// Tells the policy's observation from its input width, and checks its action width.
pub fn policy_input(policy: &MlpPolicy, model: &RobotModel) -> Result<PolicyInput, EvalError> {
    let teacher = TeacherLayout::new(model)?.teacher.len();
    let student = StudentLayout::new(model).student.len();
    let shape_error = || EvalError::PolicyShape {
        got: policy.input_size(),
        actions: policy.output_size(),
        teacher,
        student,
        expected_actions: model.num_joints(),
    };
    if policy.output_size() != model.num_joints() {
        return Err(shape_error());
    }
    match policy.input_size() {
        n if n == teacher => Ok(PolicyInput::Teacher),
        n if n == student => Ok(PolicyInput::Student),
        _ => Err(shape_error()),
    }
}

/// The run's environment turned into an evaluation one: one environment per play, the given seed,
/// starts and masks set by the evaluation, no randomisation unless asked, no time limit inside a clip.
fn eval_env_config(config: &EvalConfig, seed: u64, plays: usize, input: PolicyInput, longest_s: f64) -> EnvConfig {
    let mut env = config.env.clone();
    env.num_envs = plays;
    env.seed = seed;
    env.random_start = false;
    env.observations = ObservationSet {
        teacher: input == PolicyInput::Teacher,
        critic: false,
        student: input == PolicyInput::Student,
        reference_action: false,
    };
    if input == PolicyInput::Student {
        env = env.for_student_policy();
    }
    env.masks = MaskConfig {
        sampler: MaskSamplerConfig::Fixed { mode: NamedMode::Full },
        switch: ModeSwitch::Never,
    };
    if !config.randomize {
        env.randomization = RandomizationConfig::off();
    }
    if config.official_distance_rule {
        env.termination.distance_rule = DistanceRule::MeanKeypoint;
        env.track_masked_keypoints_only = false;
    }
    env.termination.episode_length_s = env.termination.episode_length_s.max(longest_s + 1.0);
    env
}

pub(crate) fn selection(model: &RobotModel, keypoints: Vec<usize>) -> MetricSelection {
    let (lower, upper): (Vec<usize>, Vec<usize>) = (0..model.num_joints()).partition(|&j| model.joints[j].lower_body);
    MetricSelection {
        keypoints,
        upper_joints: upper,
        lower_joints: lower,
    }
}

fn seed_evaluation(
    seed: u64,
    target: &Target,
    played: &[Played],
    motions: &MotionLibrary,
    model: &RobotModel,
) -> SeedEvaluation {
    let records: Vec<_> = played.iter().map(|p| p.record.clone()).collect();
    let every_keypoint = selection(model, (0..model.num_keypoints()).collect());
    let (all, surviving) = all_and_surviving(&records, &every_keypoint);
    let (tracked_all, tracked_surviving) = if target.tracked.is_empty() {
        (None, None)
    } else {
        let (a, s) = all_and_surviving(&records, &selection(model, target.tracked.clone()));
        (Some(a), Some(s))
    };
    SeedEvaluation {
        seed,
        metrics: MetricSet {
            all,
            surviving,
            tracked_all,
            tracked_surviving,
        },
        episodes: played
            .iter()
            .enumerate()
            .map(|(clip, p)| {
                let (alone, _) = all_and_surviving(std::slice::from_ref(&p.record), &every_keypoint);
                EpisodeOutcome {
                    clip: motions.clips()[clip].name.clone(),
                    frames: p.record.frames.len(),
                    survived: p.record.survived,
                    end: end_name(p.end).into(),
                    mpjpe_mm: alone.mpjpe_mm,
                    g_mpjpe_mm: alone.g_mpjpe_mm,
                }
            })
            .collect(),
    }
}
