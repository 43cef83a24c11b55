//! Many environments stepped in parallel with rayon, their outputs gathered into flat buffers.

use std::sync::Arc;

use hover_core::command::{CommandLayout, CommandMask, MaskSampler};
use hover_core::motion::MotionLibrary;
use hover_core::obs::{StudentLayout, TeacherLayout};
use hover_core::randomization::{EpisodeRandomizer, RandomizationCurriculum};
use hover_core::reward::{PenaltyCurriculum, RewardFunction, NUM_REWARD_TERMS};
use hover_core::robot::RobotModel;
use hover_core::termination::TerminationCheck;
use rayon::prelude::*;

use super::config::EnvConfig;
use super::slot::{Shared, Slot, SlotTiming};
use super::stats::EpisodeStats;
use super::EnvError;

/// The outputs of one step for all environments, row-major `[num_envs, len]`. Observations describe
/// the state after the step — after the reset for environments whose episode ended.
#[derive(Clone, Debug, Default)]
pub struct StepBuffers {
    pub teacher: Vec<f32>,
    pub critic: Vec<f32>,
    pub student: Vec<f32>,
    /// `[num_envs, num_actions]`, when asked for: see [`super::ObservationSet::reference_action`].
    pub reference_action: Vec<f32>,
    /// Critic observations of the states the episodes ended in (zero where none ended).
    pub final_critic: Vec<f32>,
    pub rewards: Vec<f32>,
    /// `[num_envs, NUM_REWARD_TERMS]` weighted terms.
    pub reward_terms: Vec<f32>,
    pub terminated: Vec<bool>,
    pub truncated: Vec<bool>,
    /// Episodes that ended in this step, with the index of their environment.
    pub finished: Vec<(usize, EpisodeStats)>,
}

/// Where the penalty and randomisation curricula stand.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CurriculaState {
    pub penalty_scale: f64,
    pub average_episode_length: f64,
    pub randomization_strength: f64,
    pub average_survival: f64,
}

pub struct VecEnv {
    shared: Shared,
    slots: Vec<Slot>,
    curriculum: PenaltyCurriculum,
    randomization_curriculum: RandomizationCurriculum,
    buffers: StepBuffers,
    non_finite_resets: u64,
    steps: u64,
}

impl VecEnv {
    pub fn new(model: &RobotModel, config: &EnvConfig, library: Arc<MotionLibrary>) -> Result<VecEnv, EnvError> {
        config.validate(model)?;
        if library.is_empty() {
            return Err(EnvError::NoMotions);
        }
        let command = CommandLayout::new(model);
        let randomization_curriculum = RandomizationCurriculum::new(&config.randomization_curriculum)?;
        let shared = Shared {
            model: model.clone(),
            config: config.clone(),
            library,
            teacher: TeacherLayout::new(model)?,
            student: StudentLayout::new(model),
            rewards: RewardFunction::new(&config.rewards, model)?,
            termination: TerminationCheck::new(&config.termination, model)?,
            masks: MaskSampler::new(&config.masks, &command)?,
            randomizer: EpisodeRandomizer::new(&config.randomization, model)?,
            full_mask: CommandMask::all(command.num_elements()),
            default_q: model.default_q(),
            action_scales: config.action_scales(model),
            initial_randomization_strength: randomization_curriculum.strength(),
            efforts: model.joints.iter().map(|j| j.effort).collect(),
            command,
        };
        let slots = (0..config.num_envs)
            .into_par_iter()
            .map(|i| Slot::new(&shared, i))
            .collect::<Result<Vec<_>, _>>()?;
        let mut env = VecEnv {
            curriculum: PenaltyCurriculum::new(&config.rewards.penalty_curriculum)?,
            randomization_curriculum,
            shared,
            slots,
            buffers: StepBuffers::default(),
            non_finite_resets: 0,
            steps: 0,
        };
        env.gather();
        Ok(env)
    }

    pub fn num_envs(&self) -> usize {
        self.slots.len()
    }

    pub fn num_actions(&self) -> usize {
        self.shared.model.num_joints()
    }

    pub fn model(&self) -> &RobotModel {
        &self.shared.model
    }

    pub fn config(&self) -> &EnvConfig {
        &self.shared.config
    }

    pub fn teacher_layout(&self) -> &TeacherLayout {
        &self.shared.teacher
    }

    pub fn student_layout(&self) -> &StudentLayout {
        &self.shared.student
    }

    pub fn command_layout(&self) -> &CommandLayout {
        &self.shared.command
    }

    /// Outputs of the last step (or of the initial reset).
    pub fn buffers(&self) -> &StepBuffers {
        &self.buffers
    }

    /// Environments reset because a value went non-finite, since creation.
    pub fn non_finite_resets(&self) -> u64 {
        self.non_finite_resets
    }

    /// Policy steps taken (all environments together count one).
    pub fn steps(&self) -> u64 {
        self.steps
    }

    pub fn penalty_curriculum(&self) -> &PenaltyCurriculum {
        &self.curriculum
    }

    /// Continues both curricula from a saved state (a resumed run, a reconnecting actor) instead of
    /// from their start.
    pub fn restore_curricula(&mut self, state: &CurriculaState) {
        self.curriculum
            .restore(state.penalty_scale, state.average_episode_length);
        self.randomization_curriculum
            .restore(state.randomization_strength, state.average_survival);
    }

    /// What [`Self::restore_curricula`] takes back.
    pub fn curricula_state(&self) -> CurriculaState {
        CurriculaState {
            penalty_scale: self.curriculum.scale(),
            average_episode_length: self.curriculum.average_episode_length(),
            randomization_strength: self.randomization_curriculum.strength(),
            average_survival: self.randomization_curriculum.average_survival(),
        }
    }

    /// Time the environments spent stepping since creation, summed over environments: in all, and
    /// inside the physics engine. Their ratio is what the environment costs beyond physics.
    pub fn timing(&self) -> SlotTiming {
        self.slots.iter().fold(SlotTiming::default(), |acc, s| SlotTiming {
            total: acc.total + s.timing.total,
            physics: acc.physics + s.timing.physics,
        })
    }

    /// The command mask each environment's episode uses now.
    pub fn masks(&self) -> Vec<CommandMask> {
        self.slots.iter().map(|s| s.mask().clone()).collect()
    }

    /// Starts a new episode in environment `env` at `start_time` of clip `clip` under `mask`, in place
    /// of the sampled start and mask; physics are drawn as configured (evaluation turns randomisation
    /// off). Its observations in [`Self::buffers`] are rewritten; its next episode, after this one ends,
    /// is sampled as usual.
    pub fn begin_episode(
        &mut self,
        env: usize,
        clip: usize,
        start_time: f64,
        mask: CommandMask,
    ) -> Result<(), EnvError> {
        self.check_env_and_mask(env, &mask)?;
        let clips = self.shared.library.clips();
        let duration = clips.get(clip).map(|c| c.duration()).ok_or_else(|| EnvError::Config {
            field: "clip",
            message: format!("clip {clip} is out of range: the library has {} clips", clips.len()),
        })?;
        if !(start_time.is_finite() && (0.0..=duration).contains(&start_time)) {
            return Err(EnvError::Config {
                field: "start_time",
                message: format!("{start_time} is not within clip {clip}'s 0..={duration} s"),
            });
        }
        let slot = &mut self.slots[env];
        slot.begin_episode(&self.shared, clip, start_time, Some(mask))?;
        slot.write_observations(&self.shared)?;
        slot.output.finished = None;
        self.copy_observations(env);
        Ok(())
    }

    /// Replaces environment `env`'s command mask from now on (a scripted mode switch, counted in the
    /// episode's `mode_switches`); its observations in [`Self::buffers`] are rewritten with the new mask.
    pub fn switch_mask(&mut self, env: usize, mask: CommandMask) -> Result<(), EnvError> {
        self.check_env_and_mask(env, &mask)?;
        self.slots[env].switch_mask(&self.shared, mask)?;
        self.copy_observations(env);
        Ok(())
    }

    fn check_env_and_mask(&self, env: usize, mask: &CommandMask) -> Result<(), EnvError> {
        if env >= self.slots.len() {
            return Err(EnvError::Config {
                field: "env",
                message: format!("environment {env} is out of range: there are {}", self.slots.len()),
            });
        }
        if mask.len() != self.shared.command.num_elements() {
            return Err(EnvError::Config {
                field: "mask",
                message: format!(
                    "{} elements, the command has {}",
                    mask.len(),
                    self.shared.command.num_elements()
                ),
            });
        }
        Ok(())
    }

    /// Copies environment `env`'s observations into its rows of the gathered buffers.
    fn copy_observations(&mut self, env: usize) {
        let o = &self.slots[env].output;
        for (buffer, row) in [
            (&mut self.buffers.teacher, o.teacher()),
            (&mut self.buffers.critic, &o.critic),
            (&mut self.buffers.student, o.student()),
            (&mut self.buffers.reference_action, &o.reference_action),
        ] {
            let len = row.len();
            buffer[env * len..(env + 1) * len].copy_from_slice(row);
        }
    }

    /// One policy step of every environment; `actions` is `[num_envs, num_actions]`.
    pub fn step(&mut self, actions: &[f32]) -> Result<&StepBuffers, EnvError> {
        self.step_where(actions, None)
    }

    /// One policy step of the environments whose `active` flag is set; the others stay as they are,
    /// keep their last observations and report no episode end. Evaluation uses it to spend no time on
    /// plays that are over.
    pub fn step_active(&mut self, actions: &[f32], active: &[bool]) -> Result<&StepBuffers, EnvError> {
        if active.len() != self.slots.len() {
            return Err(EnvError::Config {
                field: "active",
                message: format!("{} flags for {} environments", active.len(), self.slots.len()),
            });
        }
        self.step_where(actions, Some(active))
    }

    fn step_where(&mut self, actions: &[f32], active: Option<&[bool]>) -> Result<&StepBuffers, EnvError> {
        let na = self.num_actions();
        let expected = self.slots.len() * na;
        if actions.len() != expected {
            return Err(EnvError::ActionShape {
                expected,
                num_envs: self.slots.len(),
                num_actions: na,
                got: actions.len(),
            });
        }
        let penalty_scale = self.curriculum.scale();
        let strength = self.randomization_curriculum.strength();
        let shared = &self.shared;
        self.slots
            .par_iter_mut()
            .enumerate()
            .zip(actions.par_chunks(na))
            .try_for_each(|((i, slot), action)| {
                if active.is_none_or(|a| a[i]) {
                    slot.step(shared, action, penalty_scale, strength)
                } else {
                    slot.output.finished = None;
                    Ok(())
                }
            })?;
        self.steps += 1;
        self.gather();
        let lengths: Vec<u32> = self.buffers.finished.iter().map(|(_, s)| s.length).collect();
        if !lengths.is_empty() {
            self.curriculum.on_episodes_ended(&lengths);
            let failed = self.buffers.finished.iter().filter(|(_, s)| !s.survived()).count();
            self.randomization_curriculum.on_episodes_ended(lengths.len(), failed);
        }
        self.non_finite_resets += self.buffers.finished.iter().filter(|(_, s)| s.non_finite).count() as u64;
        Ok(&self.buffers)
    }

    fn gather(&mut self) {
        let b = &mut self.buffers;
        b.teacher.clear();
        b.critic.clear();
        b.student.clear();
        b.reference_action.clear();
        b.final_critic.clear();
        b.rewards.clear();
        b.reward_terms.clear();
        b.terminated.clear();
        b.truncated.clear();
        b.finished.clear();
        for (i, slot) in self.slots.iter().enumerate() {
            let o = &slot.output;
            b.teacher.extend_from_slice(o.teacher());
            b.critic.extend_from_slice(&o.critic);
            b.student.extend_from_slice(o.student());
            b.reference_action.extend_from_slice(&o.reference_action);
            b.final_critic.extend_from_slice(&o.final_critic);
            b.rewards.push(o.reward);
            b.reward_terms.extend_from_slice(&o.reward_terms);
            b.terminated.push(o.terminated);
            b.truncated.push(o.truncated);
            if let Some(stats) = &o.finished {
                b.finished.push((i, stats.clone()));
            }
        }
        debug_assert_eq!(b.reward_terms.len(), self.slots.len() * NUM_REWARD_TERMS);
    }

    /// Read access to one environment, for recording and evaluation.
    pub fn robot_state(&self, env: usize) -> &hover_core::state::RobotState {
        self.slots[env].robot_state()
    }

    pub fn reference(&self, env: usize) -> &hover_core::state::MotionFrame {
        self.slots[env].reference()
    }
}
