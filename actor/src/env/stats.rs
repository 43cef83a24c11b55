//! Episode statistics: what each finished episode reports for logging and evaluation.

use hover_core::reward::{RewardBreakdown, NUM_REWARD_TERMS};
use hover_core::termination::EpisodeEnd;

/// Why an episode ended.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum EndReason {
    #[default]
    Running,
    Tilt,
    UndesiredContact,
    TooFar,
    MotionEnd,
    Timeout,
    NonFinite,
}

#[derive(Clone, Debug, Default, PartialEq)]
pub struct EpisodeStats {
    pub clip: usize,
    /// Number of command elements on at the episode's start.
    pub mask_elements: usize,
    pub length: u32,
    pub duration_s: f64,
    pub episode_return: f64,
    /// Sum of each weighted reward term over the episode, by [`hover_core::reward::RewardTerm::index`].
    pub term_sums: [f64; NUM_REWARD_TERMS],
    pub mode_switches: u32,
    pub reason: EndReason,
    pub non_finite: bool,
}

impl EpisodeStats {
    pub(crate) fn started(clip: usize, mask_elements: usize) -> EpisodeStats {
        EpisodeStats {
            clip,
            mask_elements,
            ..EpisodeStats::default()
        }
    }

    pub(crate) fn record_step(&mut self, reward: &RewardBreakdown, dt: f64) {
        self.length += 1;
        self.duration_s += dt;
        self.episode_return += reward.total;
        for (sum, v) in self.term_sums.iter_mut().zip(reward.weighted) {
            *sum += v;
        }
    }

    pub(crate) fn finish(&mut self, end: &EpisodeEnd) {
        self.reason = if end.tilt {
            EndReason::Tilt
        } else if end.undesired_contact {
            EndReason::UndesiredContact
        } else if end.too_far {
            EndReason::TooFar
        } else if end.motion_ended {
            EndReason::MotionEnd
        } else {
            EndReason::Timeout
        };
    }

    /// True when the episode ended without a failure (motion end or time limit).
    pub fn survived(&self) -> bool {
        matches!(self.reason, EndReason::MotionEnd | EndReason::Timeout)
    }
}
