//! The environment's configuration: the simulation, rewards, terminations, masks, randomisation.

use hover_core::command::{CommandLayout, MaskConfig, MaskSampler};
use hover_core::obs::{ObsNoise, StudentLayout, TeacherLayout};
use hover_core::randomization::{
    EpisodeRandomizer, RandomizationConfig, RandomizationCurriculum, RandomizationCurriculumConfig,
};
use hover_core::reward::{PenaltyCurriculum, RewardConfig, RewardFunction};
use hover_core::robot::RobotModel;
use hover_core::termination::{TerminationCheck, TerminationConfig};
use serde::{Deserialize, Serialize};

use super::EnvError;
use crate::sim::SimConfig;

/// Which observations the environment writes each step; a phase asks only for those it needs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ObservationSet {
    pub teacher: bool,
    pub critic: bool,
    pub student: bool,
    /// The reference's next joint positions in default-pose action units,
    /// `(q_ref(t + Δt) − q_default) / action_scale`: added to an oracle action taken around the
    /// reference, it gives the same targets as a default-pose action (the student's DAgger label).
    pub reference_action: bool,
}

impl Default for ObservationSet {
    fn default() -> Self {
        ObservationSet {
            teacher: true,
            critic: true,
            student: true,
            reference_action: false,
        }
    }
}

/// How the action scale varies by joint.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ActionScaleRule {
    /// `action_scale` on every joint (HOVER).
    #[default]
    Uniform,
    /// `action_scale · effort / stiffness` (BeyondMimic): one action unit asks the same fraction of each
    /// joint's effort limit, so a weak PD joint such as the H1's ankle (20 N·m/rad against 40 N·m) gets
    /// 0.5 rad per unit at 0.25 instead of 0.25 rad, that is 10 N·m instead of 5.
    EffortOverStiffness,
}

/// Where a policy's joint targets are centred: target = centre + `action_scale` · action.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ActionTargets {
    /// Around the robot's default pose (HOVER's convention, and always the student's).
    #[default]
    DefaultPose,
    /// Around the reference's joint positions one policy step ahead, `q_ref(t + Δt)` (PHC's
    /// `res_action`): a zero action follows the motion, so exploration starts on the reference instead of
    /// several σ away from it. Only an oracle may use it: it observes the whole reference.
    Reference,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EnvConfig {
    pub num_envs: usize,
    pub seed: u64,
    /// Where the oracle's joint targets are centred; a student-observation policy always acts around
    /// the default pose ([`EnvConfig::for_student_policy`]).
    pub action: ActionTargets,
    /// Joint target = centre + scale · action, with scale `action_scale` (HOVER: 0.25) or, per joint,
    /// as `action_scale_rule` says.
    pub action_scale: f64,
    /// How the oracle's scale varies by joint; a student-observation policy always uses the uniform
    /// `action_scale` ([`EnvConfig::for_student_policy`]).
    pub action_scale_rule: ActionScaleRule,
    /// Actions are clipped to ±`action_clip` before use, as rsl_rl and the official code do.
    pub action_clip: f64,
    /// Episodes start at a random time of a random clip (reference state initialisation); otherwise at
    /// the clip's start.
    pub random_start: bool,
    pub observations: ObservationSet,
    /// The tracking-distance termination looks only at the keypoints the episode's mask commands (the
    /// student's view); otherwise at all of them (the oracle's).
    pub track_masked_keypoints_only: bool,
    pub sim: SimConfig,
    pub rewards: RewardConfig,
    pub termination: TerminationConfig,
    pub masks: MaskConfig,
    pub randomization: RandomizationConfig,
    /// Randomisation that starts weak and grows with survival (off: full strength from the start).
    pub randomization_curriculum: RandomizationCurriculumConfig,
}

impl Default for EnvConfig {
    fn default() -> Self {
        EnvConfig {
            num_envs: 16,
            seed: 0,
            action: ActionTargets::DefaultPose,
            action_scale: 0.25,
            action_scale_rule: ActionScaleRule::Uniform,
            action_clip: 100.0,
            random_start: true,
            observations: ObservationSet::default(),
            track_masked_keypoints_only: false,
            sim: SimConfig::default(),
            rewards: RewardConfig::default(),
            termination: TerminationConfig::default(),
            masks: MaskConfig::default(),
            randomization: RandomizationConfig::default(),
            randomization_curriculum: RandomizationCurriculumConfig::default(),
        }
    }
}

impl EnvConfig {
    /// Checks everything an environment built from this config for `model` would refuse, without
    /// building one, so that a run config is refused where it is given (`hover-train`, the coordinator
    /// at `serve`) and not when an actor first builds its environments. The error names the field.
    pub fn validate(&self, model: &RobotModel) -> Result<(), EnvError> {
        if self.num_envs == 0 {
            return Err(EnvError::Config {
                field: "num_envs",
                message: "must be at least 1".into(),
            });
        }
        for (field, value) in [("action_scale", self.action_scale), ("action_clip", self.action_clip)] {
            if !(value.is_finite() && value > 0.0) {
                return Err(EnvError::Config {
                    field,
                    message: format!("{value} must be finite and positive"),
                });
            }
        }
        self.sim.validate()?;
        RandomizationCurriculum::new(&self.randomization_curriculum)?;
        TeacherLayout::new(model)?;
        RewardFunction::new(&self.rewards, model)?;
        PenaltyCurriculum::new(&self.rewards.penalty_curriculum)?;
        TerminationCheck::new(&self.termination, model)?;
        MaskSampler::new(&self.masks, &CommandLayout::new(model))?;
        EpisodeRandomizer::new(&self.randomization, model)?;
        // Episodes build their noise from these names; a misspelt slice would fail the first episode.
        let student = StudentLayout::new(model);
        let scales = &self.randomization.observation_noise.scales;
        ObsNoise::new(&student.student, scales)?;
        // The environment keeps the history's frames in the observation from step to step
        // (`HistoryWindow`): noise there would pile up.
        for (name, &scale) in scales {
            let reaches_history = student.student.range(name).is_some_and(|r| r.end > student.head_len());
            if scale > 0.0 && reaches_history {
                return Err(EnvError::Config {
                    field: "randomization.observation_noise.scales",
                    message: format!(
                        "'{name}' is the student's history, which holds the noise-free frames of earlier steps; \
                         noise goes on the current proprioception's slices"
                    ),
                });
            }
        }
        Ok(())
    }

    /// This config for a policy on the student observation (the distilled student, an RL baseline):
    /// targets around the default pose, since such a policy is not given the whole reference.
    pub fn for_student_policy(mut self) -> EnvConfig {
        self.action = ActionTargets::DefaultPose;
        self.action_scale_rule = ActionScaleRule::Uniform;
        self
    }

    /// Radians of target per action unit, per joint of `model`.
    pub fn action_scales(&self, model: &RobotModel) -> Vec<f64> {
        model
            .joints
            .iter()
            .map(|j| match self.action_scale_rule {
                ActionScaleRule::Uniform => self.action_scale,
                ActionScaleRule::EffortOverStiffness => self.action_scale * j.effort / j.stiffness,
            })
            .collect()
    }
}
