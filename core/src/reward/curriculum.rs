//! The penalty curriculum of the official HOVER code: a scale on every penalty and regularisation term
//! that follows how long episodes last.
//!
//! Each time some episodes end, the average episode length (in policy steps) is updated as an
//! exponential moving average, `avg ← avg · (1 − n/N) + mean · n/N` with `n` the number of ended
//! episodes and `N` the averaging window. Then, if `avg` is below `level_down_threshold`, the scale is
//! multiplied by `1 − degree` (the policy cannot track yet: let it explore); if above
//! `level_up_threshold`, by `1 + degree` (it tracks: smooth it). The scale stays within
//! `[min_scale, max_scale]`. When disabled the scale is fixed at 1.

use serde::{Deserialize, Serialize};

use crate::validation::{check_finite, check_non_negative, check_positive, ValidationError};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PenaltyCurriculumConfig {
    pub enabled: bool,
    pub initial_scale: f64,
    pub min_scale: f64,
    pub max_scale: f64,
    /// Policy steps.
    pub level_down_threshold: f64,
    pub level_up_threshold: f64,
    pub degree: f64,
    /// `N`, in episodes.
    pub averaging_window: f64,
}

impl Default for PenaltyCurriculumConfig {
    fn default() -> Self {
        PenaltyCurriculumConfig {
            enabled: true,
            initial_scale: 0.5,
            min_scale: 0.0,
            max_scale: 1.0,
            level_down_threshold: 50.0,
            level_up_threshold: 125.0,
            degree: 1e-5,
            averaging_window: 10_000.0,
        }
    }
}

impl PenaltyCurriculumConfig {
    pub fn validate(&self) -> Result<(), ValidationError> {
        let f = "reward.penalty_curriculum";
        check_non_negative(&format!("{f}.min_scale"), self.min_scale)?;
        check_finite(&format!("{f}.max_scale"), self.max_scale)?;
        if self.min_scale > self.max_scale {
            return Err(ValidationError::invalid(
                format!("{f}.min_scale"),
                format!("{} is above max_scale {}", self.min_scale, self.max_scale),
            ));
        }
        check_finite(&format!("{f}.initial_scale"), self.initial_scale)?;
        if !(self.min_scale..=self.max_scale).contains(&self.initial_scale) {
            return Err(ValidationError::invalid(
                format!("{f}.initial_scale"),
                format!("{} is outside [min_scale, max_scale]", self.initial_scale),
            ));
        }
        check_non_negative(&format!("{f}.level_down_threshold"), self.level_down_threshold)?;
        check_non_negative(&format!("{f}.level_up_threshold"), self.level_up_threshold)?;
        if self.level_down_threshold > self.level_up_threshold {
            return Err(ValidationError::invalid(
                format!("{f}.level_down_threshold"),
                "is above level_up_threshold",
            ));
        }
        check_non_negative(&format!("{f}.degree"), self.degree)?;
        check_positive(&format!("{f}.averaging_window"), self.averaging_window)
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct PenaltyCurriculum {
    config: PenaltyCurriculumConfig,
    scale: f64,
    average_episode_length: f64,
}

impl PenaltyCurriculum {
    pub fn new(config: &PenaltyCurriculumConfig) -> Result<PenaltyCurriculum, ValidationError> {
        config.validate()?;
        Ok(PenaltyCurriculum {
            config: config.clone(),
            scale: if config.enabled { config.initial_scale } else { 1.0 },
            average_episode_length: 0.0,
        })
    }

    /// The current scale on penalty and regularisation terms.
    pub fn scale(&self) -> f64 {
        self.scale
    }

    pub fn average_episode_length(&self) -> f64 {
        self.average_episode_length
    }

    /// Records the lengths (policy steps) of the episodes that just ended and updates the scale.
    pub fn on_episodes_ended(&mut self, lengths: &[u32]) {
        if !self.config.enabled || lengths.is_empty() {
            return;
        }
        let n = lengths.len() as f64;
        let mean = lengths.iter().map(|&l| l as f64).sum::<f64>() / n;
        let w = (n / self.config.averaging_window).min(1.0);
        self.average_episode_length = self.average_episode_length * (1.0 - w) + mean * w;
        if self.average_episode_length < self.config.level_down_threshold {
            self.scale *= 1.0 - self.config.degree;
        } else if self.average_episode_length > self.config.level_up_threshold {
            self.scale *= 1.0 + self.config.degree;
        }
        self.scale = self.scale.clamp(self.config.min_scale, self.config.max_scale);
    }

    /// Restores a saved state (for resuming training).
    pub fn restore(&mut self, scale: f64, average_episode_length: f64) {
        self.scale = scale.clamp(self.config.min_scale, self.config.max_scale);
        self.average_episode_length = average_episode_length;
    }
}
