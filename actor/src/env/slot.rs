//! One environment: a simulated robot, the episode it is in, and the step that advances both.

use std::collections::VecDeque;
use std::sync::Arc;
use std::time::{Duration, Instant};

use hover_core::command::{CommandLayout, CommandMask};
use hover_core::kinematics;
use hover_core::kinematics::Twist;
use hover_core::math::{DVec3, Pose};
use hover_core::motion::MotionLibrary;
use hover_core::obs::{all_finite, ObsNoise, StudentLayout, TeacherLayout};
use hover_core::obs::{HistoryWindow, KeypointStates, KeypointView, PrivilegedInput, TeacherInput};
use hover_core::randomization::{delayed_targets_age, EpisodeRandomization, EpisodeRandomizer, PushMode};
use hover_core::reward::NUM_REWARD_TERMS;
use hover_core::reward::{FeetTracker, FootEvent, FootState, RewardFunction, RewardInput};
use hover_core::robot::RobotModel;
use hover_core::state::{MotionFrame, RobotState};
use hover_core::termination::{TerminationCheck, TerminationInput};
use hover_core::validation::ValidationError;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::config::{ActionTargets, EnvConfig};
use super::stats::{EndReason, EpisodeStats};
use super::EnvError;
use crate::sim::{simulator, PhysicsParams, Simulator};

/// What every environment shares: the model, layouts, reward and termination rules, samplers.
pub(crate) struct Shared {
    pub model: RobotModel,
    pub config: EnvConfig,
    pub library: Arc<MotionLibrary>,
    pub command: CommandLayout,
    pub teacher: TeacherLayout,
    pub student: StudentLayout,
    pub rewards: RewardFunction,
    pub termination: TerminationCheck,
    pub masks: hover_core::command::MaskSampler,
    pub randomizer: EpisodeRandomizer,
    /// The oracle is asked to track every keypoint.
    pub full_mask: CommandMask,
    /// The model's default joint positions: the centre of default-pose targets.
    pub default_q: Vec<f64>,
    /// Radians of target per action unit, per joint ([`EnvConfig::action_scales`]).
    pub action_scales: Vec<f64>,
    /// The randomisation curriculum's strength before any episode has ended.
    pub initial_randomization_strength: f64,
    /// Each joint's effort limit (N·m), the scale of its torque noise.
    pub efforts: Vec<f64>,
}

/// One environment's outputs of a step, written in place.
pub(crate) struct SlotOutput {
    /// The teacher observation where the critic's is not written; with the critic's, the teacher's is its
    /// first part and is read there ([`teacher`](Self::teacher)), not copied.
    teacher_alone: Vec<f32>,
    teacher_len: usize,
    pub critic: Vec<f32>,
    /// The student observation with its history in place, where it is written.
    student: Option<HistoryWindow>,
    /// See [`super::ObservationSet::reference_action`].
    pub reference_action: Vec<f32>,
    /// The critic observation of the state the step ended in, before any reset (for bootstrapping a
    /// truncated episode).
    pub final_critic: Vec<f32>,
    pub reward: f32,
    pub reward_terms: [f32; NUM_REWARD_TERMS],
    pub terminated: bool,
    pub truncated: bool,
    pub finished: Option<EpisodeStats>,
}

impl SlotOutput {
    fn new(shared: &Shared) -> SlotOutput {
        let set = shared.config.observations;
        let len = |on: bool, n: usize| if on { n } else { 0 };
        SlotOutput {
            teacher_alone: vec![0.0; len(set.teacher && !set.critic, shared.teacher.teacher.len())],
            teacher_len: len(set.teacher, shared.teacher.teacher.len()),
            critic: vec![0.0; len(set.critic, shared.teacher.critic.len())],
            student: set.student.then(|| HistoryWindow::new(&shared.student)),
            reference_action: vec![0.0; len(set.reference_action, shared.model.num_joints())],
            final_critic: vec![0.0; len(set.critic, shared.teacher.critic.len())],
            reward: 0.0,
            reward_terms: [0.0; NUM_REWARD_TERMS],
            terminated: false,
            truncated: false,
            finished: None,
        }
    }

    /// The student observation (empty when it is not written).
    pub fn student(&self) -> &[f32] {
        self.student.as_ref().map_or(&[], HistoryWindow::observation)
    }

    /// The teacher observation (empty when it is not written).
    pub fn teacher(&self) -> &[f32] {
        if self.teacher_alone.is_empty() {
            &self.critic[..self.teacher_len.min(self.critic.len())]
        } else {
            &self.teacher_alone
        }
    }
}

/// The episode an environment is in.
struct Episode {
    clip: usize,
    start_time: f64,
    steps: u32,
    mask: CommandMask,
    randomization: EpisodeRandomization,
    /// Noise on the student's proprioception (the teacher sees the simulator's exact state).
    obs_noise: ObsNoise,
    next_push_s: Option<f64>,
    /// The policy step from which the tracking-distance rule applies again after a push.
    distance_checked_from_step: u32,
    stats: EpisodeStats,
}

pub(crate) struct Slot {
    index: usize,
    sim: Box<dyn Simulator>,
    rng: ChaCha8Rng,
    /// The student's observation noise draws from its own stream, so that which observations a phase
    /// writes never changes the episodes.
    noise_rng: ChaCha8Rng,
    episode: Episode,
    state: RobotState,
    keypoints: KeypointStates,
    reference: MotionFrame,
    proprio: Vec<f32>,
    action: Vec<f32>,
    last_action: Vec<f32>,
    previous_qd: Vec<f64>,
    /// The targets of the last policy steps, newest first, as many as the episode's control delay
    /// reaches back.
    previous_targets: VecDeque<Vec<f64>>,
    targets: Vec<f64>,
    /// The reference's joint positions one policy step ahead: the centre of the next targets when
    /// `ActionTargets::Reference`.
    next_reference_q: Vec<f64>,
    /// The torque noise of each physics step of a policy step, one joint vector after another.
    torque_noise: Vec<f64>,
    torques: Vec<f64>,
    feet: FeetTracker,
    foot_states: Vec<FootState>,
    foot_events: Vec<FootEvent>,
    body_forces: Vec<DVec3>,
    /// The feet's entries of `body_forces`, for the critic.
    foot_forces: Vec<DVec3>,
    /// The world frames of every body for the state, by the model's kinematics (kept for their allocations).
    body_poses: Vec<Pose>,
    body_twists: Vec<Twist>,
    /// The randomisation curriculum's strength for the episodes this environment starts.
    randomization_strength: f64,
    /// The engine's parameters of the episode (kept for their allocations).
    physics_params: PhysicsParams,
    pub output: SlotOutput,
    pub timing: SlotTiming,
}

/// Time this environment spent stepping, in all and inside the physics engine: every call into the
/// simulator (its steps; the targets, torque offsets and pushes it is given, and the parameters and state
/// when an episode starts; the state, body frames and contact forces read from it).
#[derive(Clone, Copy, Debug, Default)]
pub struct SlotTiming {
    pub total: Duration,
    pub physics: Duration,
}

/// What the teacher observes of a state and its reference (the critic's observation holds it too).
fn teacher_input<'a>(
    state: &'a RobotState,
    keypoints: &'a KeypointStates,
    reference: &'a MotionFrame,
    last_action: &'a [f32],
) -> TeacherInput<'a> {
    TeacherInput {
        robot_root: &state.root,
        robot: keypoints.view(),
        reference: KeypointView::of_reference(reference),
        last_action,
    }
}

/// The seed of environment `index`'s generator: independent of how environments are spread on threads.
fn slot_seed(seed: u64, index: usize) -> u64 {
    // SplitMix64 of (seed, index), so neighbouring environments get unrelated streams.
    let mut z = seed ^ (index as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

impl Slot {
    pub fn new(shared: &Shared, index: usize) -> Result<Slot, EnvError> {
        let model = &shared.model;
        let sim = simulator(model, &shared.config.sim, &PhysicsParams::nominal(model))?;
        let n = model.num_joints();
        let state = RobotState::default_standing(model);
        let reference = MotionFrame::from_state(model, &state);
        let mut slot = Slot {
            index,
            sim,
            rng: ChaCha8Rng::seed_from_u64(slot_seed(shared.config.seed, index)),
            noise_rng: {
                let mut rng = ChaCha8Rng::seed_from_u64(slot_seed(shared.config.seed, index));
                rng.set_stream(1);
                rng
            },
            episode: Episode {
                clip: 0,
                start_time: 0.0,
                steps: 0,
                mask: shared.full_mask.clone(),
                randomization: EpisodeRandomization::identity(model),
                obs_noise: ObsNoise::none(&shared.student.student),
                next_push_s: None,
                distance_checked_from_step: 0,
                stats: EpisodeStats::default(),
            },
            keypoints: KeypointStates::from_state(model, &state),
            state,
            reference,
            proprio: vec![0.0; shared.student.proprioception.len()],
            action: vec![0.0; n],
            last_action: vec![0.0; n],
            previous_qd: vec![0.0; n],
            previous_targets: VecDeque::new(),
            targets: model.default_q(),
            next_reference_q: model.default_q(),
            torque_noise: vec![0.0; shared.config.sim.decimation * n],
            torques: vec![0.0; n],
            feet: FeetTracker::new(model.feet.len()),
            foot_states: Vec::with_capacity(model.feet.len()),
            foot_events: vec![FootEvent::default(); model.feet.len()],
            body_forces: vec![DVec3::ZERO; model.bodies.len()],
            foot_forces: Vec::with_capacity(model.feet.len()),
            body_poses: Vec::with_capacity(model.bodies.len()),
            body_twists: Vec::with_capacity(model.bodies.len()),
            randomization_strength: shared.initial_randomization_strength,
            physics_params: PhysicsParams::nominal(model),
            output: SlotOutput::new(shared),
            timing: SlotTiming::default(),
        };
        slot.reset(shared)?;
        slot.write_observations(shared)?;
        slot.timing = SlotTiming::default();
        Ok(slot)
    }

    pub fn mask(&self) -> &CommandMask {
        &self.episode.mask
    }

    /// Starts a new episode: a clip and start time, a mask, the episode's physics, the reference state.
    fn reset(&mut self, shared: &Shared) -> Result<(), EnvError> {
        let config = &shared.config;
        let (clip, start_time) = if config.random_start {
            let min_remaining = 2.0 * config.sim.control_dt();
            shared
                .library
                .sample_episode_start(&mut self.rng, min_remaining)
                .ok_or(EnvError::NoMotions)?
        } else {
            (
                shared.library.sample_clip(&mut self.rng).ok_or(EnvError::NoMotions)?,
                0.0,
            )
        };
        self.begin_episode(shared, clip, start_time, None)
    }

    /// Starts an episode at `start_time` of `clip`, with `mask` or else one drawn from the sampler; the
    /// physics are drawn as configured. Evaluation calls it to play a given clip under a given mode.
    pub fn begin_episode(
        &mut self,
        shared: &Shared,
        clip: usize,
        start_time: f64,
        mask: Option<CommandMask>,
    ) -> Result<(), EnvError> {
        let model = &shared.model;
        // The episode's draws go into the last episode's buffers: an environment resets every few dozen
        // steps.
        let randomization = &mut self.episode.randomization;
        shared
            .randomizer
            .sample_scaled_into(&mut self.rng, self.randomization_strength, randomization);
        let params = &mut self.physics_params;
        params.friction = randomization.friction_scale;
        params.mass_scales.clone_from(&randomization.mass_scales);
        params.torso_com_offset = randomization.torso_com_offset;
        params.stiffness_scales.clone_from(&randomization.kp_scales);
        params.damping_scales.clone_from(&randomization.kd_scales);
        shared.library.clips()[clip].sample_into(start_time, &mut self.reference);
        self.reference.robot_state_into(&mut self.state);
        self.torque_noise.fill(0.0);
        let engine_started = Instant::now();
        self.sim.set_physics_params(&self.physics_params)?;
        self.sim
            .set_joint_torque_offsets(&self.torque_noise[..model.num_joints()])?;
        // Setting the state keeps the world (and its contact cache) instead of rebuilding it: a rebuild per
        // episode costs more than the environment's whole per-step work, and the run stays deterministic.
        self.sim.set_state(&self.state)?;
        self.sim.read_state(&mut self.state);
        let from_engine = self
            .sim
            .engine_body_frames_into(&mut self.body_poses, &mut self.body_twists);
        self.timing.physics += engine_started.elapsed();
        self.finish_body_frames(model, from_engine);
        let mask = mask.unwrap_or_else(|| shared.masks.sample(&mut self.rng));
        let episode = &mut self.episode;
        episode
            .obs_noise
            .set(&shared.student.student, &episode.randomization.observation_noise)?;
        episode.clip = clip;
        episode.start_time = start_time;
        episode.steps = 0;
        episode.stats = EpisodeStats::started(clip, mask.count_on());
        episode.mask = mask;
        episode.next_push_s = episode.randomization.push_interval_s;
        episode.distance_checked_from_step = 0;
        self.last_action.fill(0.0);
        self.previous_qd.copy_from_slice(&self.state.qd);
        let decimation = shared.config.sim.decimation as u32;
        let delay = self.episode.randomization.control_delay_physics_steps(decimation);
        let reach = delayed_targets_age(delay, 0, decimation) as usize;
        self.previous_targets.resize_with(reach, Vec::new);
        for targets in &mut self.previous_targets {
            targets.clone_from(&self.state.q);
        }
        self.feet.reset();
        // The new episode has no contact history yet: the critic must not see the last episode's forces.
        self.body_forces.fill(DVec3::ZERO);
        if let Some(window) = self.output.student.as_mut() {
            shared.student.write_proprioception(&self.state, &mut self.proprio)?;
            window.fill(&self.proprio, &self.last_action)?;
        }
        Ok(())
    }

    /// Advances one policy step with `action`; writes the step's outputs and resets when the episode ends.
    pub fn step(
        &mut self,
        shared: &Shared,
        action: &[f32],
        penalty_scale: f64,
        randomization_strength: f64,
    ) -> Result<(), EnvError> {
        let started = Instant::now();
        self.randomization_strength = randomization_strength;
        self.output.finished = None;
        let result = self
            .advance_physics(shared, action)
            .and_then(|frames_from_engine| self.advance_task(shared, frames_from_engine, penalty_scale));
        let healthy = match result {
            Ok(()) => self.outputs_finite(),
            // A non-finite value anywhere in the step (the observations' writers and the rules refuse one
            // as invalid: a value beyond `f32`, a blown-up simulation) ends this episode alone; a wrong
            // length is a fault of the code, and stops the step.
            Err(EnvError::NonFinite(_) | EnvError::Core(ValidationError::Invalid { .. })) => false,
            Err(e) => return Err(e),
        };
        if !healthy {
            // Nothing of a non-finite step reaches a network: the step ends the episode with no reward
            // and no bootstrap, and the environment starts afresh.
            self.output.reward = 0.0;
            self.output.reward_terms = [0.0; NUM_REWARD_TERMS];
            self.output.terminated = true;
            self.output.truncated = false;
            self.output.final_critic.fill(0.0);
            // The episode is over: a new one replaces it below.
            let mut stats = std::mem::take(&mut self.episode.stats);
            stats.non_finite = true;
            stats.reason = EndReason::NonFinite;
            self.output.finished = Some(stats);
            self.reset(shared)?;
            self.write_observations(shared)?;
        }
        self.timing.total += started.elapsed();
        Ok(())
    }

    /// The physics steps of a policy step and the engine's reads after them; whether the engine wrote the
    /// body frames.
    fn advance_physics(&mut self, shared: &Shared, action: &[f32]) -> Result<bool, EnvError> {
        let model = &shared.model;
        let config = &shared.config;
        if let Some(i) = action.iter().position(|a| !a.is_finite()) {
            return Err(EnvError::NonFinite(format!(
                "action[{i}] of environment {}",
                self.index
            )));
        }
        for (a, &raw) in self.action.iter_mut().zip(action) {
            *a = raw.clamp(-config.action_clip as f32, config.action_clip as f32);
        }
        let centres: &[f64] = match config.action {
            ActionTargets::DefaultPose => &shared.default_q,
            ActionTargets::Reference => &self.next_reference_q,
        };
        for (((t, centre), a), scale) in self
            .targets
            .iter_mut()
            .zip(centres)
            .zip(&self.action)
            .zip(&shared.action_scales)
        {
            *t = centre + scale * f64::from(*a);
        }

        // Physics: the targets of `delay` physics steps ago act (the episode starts with the initial pose
        // as every earlier target); torque noise is drawn for every physics step, all drawn before the
        // engine runs so that the engine's time is its own.
        let decimation = config.sim.decimation as u32;
        let delay = self.episode.randomization.control_delay_physics_steps(decimation);
        let noisy = self.episode.randomization.torque_noise_scale > 0.0;
        if noisy {
            self.episode
                .randomization
                .sample_torque_noise(&shared.efforts, &mut self.rng, &mut self.torque_noise);
        }
        // The step's end, and a push due by then, drawn after the torque noise as the generator's order has it.
        self.episode.steps += 1;
        let control_dt = config.sim.control_dt();
        let episode_time = f64::from(self.episode.steps) * control_dt;
        let push = match self.episode.next_push_s {
            Some(at) if episode_time >= at => {
                let push = &config.randomization.push;
                self.episode.distance_checked_from_step = self.episode.steps + push.distance_grace_steps;
                self.episode.next_push_s = self.episode.randomization.push_interval_s.map(|i| at + i);
                Some((push.mode, self.episode.randomization.sample_push(&mut self.rng)))
            }
            _ => None,
        };
        self.torques.fill(0.0);
        self.previous_qd.copy_from_slice(&self.state.qd);
        let physics_started = Instant::now();
        for (substep, noise) in (0..config.sim.decimation).zip(self.torque_noise.chunks_exact(model.num_joints())) {
            let targets = match delayed_targets_age(delay, substep as u32, decimation) as usize {
                0 => &self.targets,
                age => &self.previous_targets[age - 1],
            };
            self.sim.set_joint_targets(targets)?;
            if noisy {
                self.sim.set_joint_torque_offsets(noise)?;
            }
            self.sim.step();
            for (sum, t) in self.torques.iter_mut().zip(self.sim.applied_torques()) {
                *sum += t / config.sim.decimation as f64;
            }
        }

        // What the engine is told and asked after its steps, in the same timed stretch: the push, then the
        // state, the body frames where the engine has them, and the contact forces.
        match push {
            Some((PushMode::Set, v)) => self.sim.set_root_horizontal_velocity(v)?,
            Some((PushMode::Add, v)) => self.sim.apply_root_push(v)?,
            None => {}
        }
        self.sim.read_state(&mut self.state);
        let from_engine = self
            .sim
            .engine_body_frames_into(&mut self.body_poses, &mut self.body_twists);
        self.sim.ground_contact_forces(&mut self.body_forces);
        self.timing.physics += physics_started.elapsed();
        if let Some(mut oldest) = self.previous_targets.pop_back() {
            oldest.copy_from_slice(&self.targets);
            self.previous_targets.push_front(oldest);
        }
        if !self.state.is_finite() {
            return Err(EnvError::NonFinite(format!(
                "robot state of environment {}",
                self.index
            )));
        }
        Ok(from_engine)
    }

    /// The rest of a policy step after its physics: the body frames and keypoints, the reference,
    /// termination, rewards, the history and the observations.
    fn advance_task(&mut self, shared: &Shared, frames_from_engine: bool, penalty_scale: f64) -> Result<(), EnvError> {
        let model = &shared.model;
        let config = &shared.config;
        let control_dt = config.sim.control_dt();
        let episode_time = f64::from(self.episode.steps) * control_dt;
        let clip = &shared.library.clips()[self.episode.clip];
        let motion_time = self.episode.start_time + episode_time;
        // The reference's loads start here, after the physics steps (which would evict them), and overlap
        // the keypoints' work.
        clip.prefetch(motion_time);
        self.finish_body_frames(model, frames_from_engine);
        let (poses, twists) = (&self.body_poses, &self.body_twists);
        let motion_ended = motion_time > clip.duration() && !clip.looping;
        clip.sample_into(motion_time, &mut self.reference);

        self.foot_states.clear();
        for &foot in &model.feet {
            self.foot_states.push(FootState {
                contact_force: self.body_forces[foot],
                linear_velocity: twists[foot].linear,
                rotation: poses[foot].rotation,
                height: poses[foot].translation.z,
            });
        }
        self.feet.update(
            &self.foot_states,
            config.rewards.limits.contact_threshold,
            control_dt,
            &mut self.foot_events,
        );

        let tracked = if shared.config.track_masked_keypoints_only {
            &self.episode.mask
        } else {
            &shared.full_mask
        };
        let end = shared.termination.check(&TerminationInput {
            root_rotation: self.state.root.rotation,
            body_contact_forces: &self.body_forces,
            robot_keypoints: &self.keypoints.positions,
            reference_keypoints: &self.reference.keypoint_positions,
            tracked,
            episode_time_s: episode_time,
            motion_ended,
            check_distance: self.episode.steps >= self.episode.distance_checked_from_step,
        })?;

        let breakdown = shared.rewards.compute(
            &RewardInput {
                robot: &self.state,
                previous_qd: &self.previous_qd,
                robot_keypoints: self.keypoints.view(),
                reference: &self.reference,
                torques: &self.torques,
                action: &self.action,
                previous_action: &self.last_action,
                feet: &self.foot_states,
                foot_events: &self.foot_events,
                terminated: end.failed(),
                dt: control_dt,
            },
            penalty_scale,
        )?;
        self.output.reward = breakdown.total as f32;
        for (dst, v) in self.output.reward_terms.iter_mut().zip(breakdown.weighted) {
            *dst = v as f32;
        }
        self.output.terminated = end.terminated();
        self.output.truncated = end.truncated();
        self.episode.stats.record_step(&breakdown, control_dt);

        self.last_action.copy_from_slice(&self.action);
        // The proprioception history is the student's alone.
        if let Some(window) = self.output.student.as_mut() {
            shared.student.write_proprioception(&self.state, &mut self.proprio)?;
            window.push(&self.proprio, &self.last_action)?;
        }
        if shared.masks.maybe_switch(&mut self.episode.mask, &mut self.rng) {
            self.episode.stats.mode_switches += 1;
        }
        if end.done() {
            // Of the state the episode ended in, only the critic's observation is seen (to bootstrap a
            // truncated episode); the others are of the next episode's first state.
            if shared.config.observations.critic {
                self.write_critic(shared)?;
                self.output.final_critic.copy_from_slice(&self.output.critic);
            }
            // The episode is over: a new one replaces it below.
            let mut stats = std::mem::take(&mut self.episode.stats);
            stats.finish(&end);
            self.output.finished = Some(stats);
            self.reset(shared)?;
        }
        self.write_observations(shared)
    }

    /// Replaces the episode's mask from now on and rewrites the observations with it (a scripted mode
    /// switch).
    pub fn switch_mask(&mut self, shared: &Shared, mask: CommandMask) -> Result<(), EnvError> {
        self.episode.mask = mask;
        self.episode.stats.mode_switches += 1;
        self.write_observations(shared)
    }

    /// Completes the body frames of the state, and computes the keypoints' from them, once per state in
    /// the slot's buffers. The engine has written its own frames where it computes them anyway (MuJoCo,
    /// for its next step; asked inside the engine's timed stretch); otherwise (`from_engine` false) they
    /// come from the model's kinematics (the two agree to rounding, tested per engine).
    fn finish_body_frames(&mut self, model: &RobotModel, from_engine: bool) {
        let (poses, twists) = (&mut self.body_poses, &mut self.body_twists);
        if !from_engine {
            kinematics::body_poses_into(model, &self.state.root, &self.state.q, poses);
            kinematics::body_twists_into(model, poses, self.state.root_twist, &self.state.qd, twists);
        }
        self.keypoints.set_from_body_frames(model, poses, twists);
    }

    /// Writes the observations of the current state (and reference) into the outputs.
    pub fn write_observations(&mut self, shared: &Shared) -> Result<(), EnvError> {
        let set = shared.config.observations;
        if set.reference_action || shared.config.action == ActionTargets::Reference {
            self.sample_next_reference_q(shared);
        }
        if set.reference_action {
            let scale = shared.config.action_scale;
            for ((dst, q), default) in self
                .output
                .reference_action
                .iter_mut()
                .zip(&self.next_reference_q)
                .zip(&shared.default_q)
            {
                *dst = ((q - default) / scale) as f32;
            }
        }
        if set.teacher && !set.critic {
            let input = teacher_input(&self.state, &self.keypoints, &self.reference, &self.last_action);
            shared.teacher.write_teacher(&input, &mut self.output.teacher_alone)?;
        }
        if set.critic {
            self.write_critic(shared)?;
        }
        if let Some(window) = self.output.student.as_mut() {
            // The history is already in place (pushed with the step); only the head is written.
            let (state, reference, mask) = (&self.state, &self.reference, &self.episode.mask);
            shared.student.write_head(
                &self.proprio,
                state,
                reference,
                mask,
                &self.last_action,
                window.head_mut(),
            )?;
            // Noise that overflows a value ends the episode as any non-finite output does; the config
            // keeps it off the history (`EnvConfig::validate`).
            self.episode
                .obs_noise
                .apply(window.observation_mut(), &mut self.noise_rng)
                .map_err(|e| EnvError::NonFinite(format!("student observation of environment {}: {e}", self.index)))?;
        }
        Ok(())
    }

    /// Writes the critic observation (which holds the teacher's).
    fn write_critic(&mut self, shared: &Shared) -> Result<(), EnvError> {
        let input = teacher_input(&self.state, &self.keypoints, &self.reference, &self.last_action);
        self.foot_forces.clear();
        self.foot_forces
            .extend(shared.model.feet.iter().map(|&f| self.body_forces[f]));
        let privileged = PrivilegedInput {
            randomization: &self.episode.randomization,
            feet_contact_forces: &self.foot_forces,
            robot_root: &self.state.root,
            root_linear_velocity: self.state.root_twist.linear,
        };
        shared
            .teacher
            .write_critic(&input, &privileged, &mut self.output.critic)?;
        Ok(())
    }

    /// The reference's joint positions at the end of the coming policy step.
    fn sample_next_reference_q(&mut self, shared: &Shared) {
        let next_s = f64::from(self.episode.steps + 1) * shared.config.sim.control_dt();
        shared.library.clips()[self.episode.clip]
            .joint_positions_into(self.episode.start_time + next_s, &mut self.next_reference_q);
    }

    /// Whether the outputs that no writer has checked are finite: the observations' writers refuse a
    /// non-finite observation themselves (the student's noise checks what it changed, and the final
    /// critic observation is a copy of a checked one).
    fn outputs_finite(&self) -> bool {
        let o = &self.output;
        o.reward.is_finite() && all_finite(&o.reference_action)
    }

    /// The robot state now (for recording and evaluation).
    pub fn robot_state(&self) -> &RobotState {
        &self.state
    }

    pub fn reference(&self) -> &MotionFrame {
        &self.reference
    }
}
