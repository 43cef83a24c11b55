//! Evaluation results: plain data, serialised as JSON per checkpoint.

use hover_core::metrics::TrackingMetrics;
use serde::{Deserialize, Serialize};

use super::summary::mean_and_spread_of;
use super::PolicyInput;

/// The paper's four views of one evaluation: all or surviving episodes, all or tracked keypoints.
/// The tracked views exist only for modes that command keypoints; in them the keypoint metrics average
/// over the commanded keypoints alone (the joint and root metrics are those of the full views).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MetricSet {
    pub all: TrackingMetrics,
    pub surviving: TrackingMetrics,
    pub tracked_all: Option<TrackingMetrics>,
    pub tracked_surviving: Option<TrackingMetrics>,
}

/// Mean and spread of a [`MetricSet`] over seeds.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Spread {
    pub mean: MetricSet,
    pub spread: MetricSet,
}

impl Spread {
    pub fn over(sets: &[&MetricSet]) -> Spread {
        let (mut mean, mut spread) = (MetricSet::default(), MetricSet::default());
        let combine = |pick: fn(&MetricSet) -> Option<&TrackingMetrics>| {
            let values: Vec<&TrackingMetrics> = sets.iter().filter_map(|s| pick(s)).collect();
            (values.len() == sets.len() && !values.is_empty()).then(|| mean_and_spread_of(&values))
        };
        if let Some((m, s)) = combine(|s| Some(&s.all)) {
            (mean.all, spread.all) = (m, s);
        }
        if let Some((m, s)) = combine(|s| Some(&s.surviving)) {
            (mean.surviving, spread.surviving) = (m, s);
        }
        if let Some((m, s)) = combine(|s| s.tracked_all.as_ref()) {
            (mean.tracked_all, spread.tracked_all) = (Some(m), Some(s));
        }
        if let Some((m, s)) = combine(|s| s.tracked_surviving.as_ref()) {
            (mean.tracked_surviving, spread.tracked_surviving) = (Some(m), Some(s));
        }
        Spread { mean, spread }
    }
}

/// How one clip's play ended.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EpisodeOutcome {
    pub clip: String,
    pub frames: usize,
    pub survived: bool,
    /// `motion_end`, `tilt`, `undesired_contact`, `too_far`, `timeout` or `non_finite`.
    pub end: String,
    /// This play's root-relative and global keypoint errors over all keypoints (mm), over the frames it
    /// lasted.
    #[serde(default)]
    pub mpjpe_mm: f64,
    #[serde(default)]
    pub g_mpjpe_mm: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SeedEvaluation {
    pub seed: u64,
    pub metrics: MetricSet,
    pub episodes: Vec<EpisodeOutcome>,
}

/// One mode (or the oracle) over all seeds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ModeEvaluation {
    /// The mode's name (`exbody`, `h2o`, ...), or `oracle`.
    pub mode: String,
    /// Names of the keypoints the mode commands (all of them for the oracle).
    pub tracked_keypoints: Vec<String>,
    pub summary: Spread,
    pub seeds: Vec<SeedEvaluation>,
}

/// One scripted switch in one seed. `before` covers the window before the switch (its survival: the
/// fraction of clips still running at the switch); `after` covers the window after it, over the clips
/// that reached the switch (its survival: the fraction of those that did not fail within the window).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SwitchSeed {
    pub seed: u64,
    pub before: TrackingMetrics,
    pub after: TrackingMetrics,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SwitchEvaluation {
    pub from: String,
    pub to: String,
    pub at_fraction: f64,
    pub window_s: f64,
    /// Mean and spread over seeds of the window before the switch.
    pub before_mean: TrackingMetrics,
    pub before_spread: TrackingMetrics,
    /// Mean and spread over seeds of the window after the switch.
    pub after_mean: TrackingMetrics,
    pub after_spread: TrackingMetrics,
    pub seeds: Vec<SwitchSeed>,
}

/// Everything one policy's evaluation produced.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EvalResults {
    /// A label for reports (the run or checkpoint).
    pub label: String,
    pub policy_input: PolicyInput,
    pub clips: Vec<String>,
    pub seeds: Vec<u64>,
    pub randomized: bool,
    pub max_clip_seconds: Option<f64>,
    pub modes: Vec<ModeEvaluation>,
    pub switches: Vec<SwitchEvaluation>,
}

impl EvalResults {
    pub fn mode(&self, name: &str) -> Option<&ModeEvaluation> {
        self.modes.iter().find(|m| m.mode == name)
    }
}
