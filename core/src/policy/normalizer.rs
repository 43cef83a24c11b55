//! The observation normaliser applied before the first layer.

use super::error::PolicyError;

/// Frozen running-statistics normaliser: x ↦ clip((x − mean) / sqrt(var + ε), −clip, clip), per element.
///
/// The denominator is computed once in f32 exactly as the learner computes it, so the normalised input
/// here is bit-identical to the learner's.
#[derive(Debug, Clone, PartialEq)]
pub struct ObservationNormalizer {
    mean: Vec<f32>,
    var: Vec<f32>,
    denominator: Vec<f32>,
    clip: f32,
    epsilon: f32,
}

impl ObservationNormalizer {
    /// Builds a normaliser; `mean` and `var` must have the same length, `var` ≥ 0, `clip` > 0, `epsilon` ≥ 0.
    pub fn new(mean: Vec<f32>, var: Vec<f32>, clip: f32, epsilon: f32) -> Result<Self, PolicyError> {
        if !(clip.is_finite() && clip > 0.0) {
            return Err(PolicyError::InvalidNormalizer {
                field: "obs_clip",
                value: clip,
            });
        }
        if !(epsilon.is_finite() && epsilon >= 0.0) {
            return Err(PolicyError::InvalidNormalizer {
                field: "obs_epsilon",
                value: epsilon,
            });
        }
        if var.len() != mean.len() {
            return Err(PolicyError::WrongShape {
                name: super::format::NORMALIZER_VAR.to_owned(),
                expected: vec![mean.len()],
                found: vec![var.len()],
            });
        }
        if let Some(index) = mean.iter().position(|m| !m.is_finite()) {
            return Err(PolicyError::NonFinite {
                name: super::format::NORMALIZER_MEAN.to_owned(),
                index,
            });
        }
        if let Some(index) = var.iter().position(|v| !(v.is_finite() && *v >= 0.0)) {
            return Err(PolicyError::NonFinite {
                name: super::format::NORMALIZER_VAR.to_owned(),
                index,
            });
        }
        let denominator = normalizer_denominator(&var, epsilon);
        Ok(Self {
            mean,
            var,
            denominator,
            clip,
            epsilon,
        })
    }

    /// Number of observation elements.
    pub fn len(&self) -> usize {
        self.mean.len()
    }

    /// True when the normaliser covers no element.
    pub fn is_empty(&self) -> bool {
        self.mean.is_empty()
    }

    /// Running mean per element.
    pub fn mean(&self) -> &[f32] {
        &self.mean
    }

    /// Running (population) variance per element.
    pub fn var(&self) -> &[f32] {
        &self.var
    }

    /// Clip applied to the normalised value.
    pub fn clip(&self) -> f32 {
        self.clip
    }

    /// Epsilon added to the variance.
    pub fn epsilon(&self) -> f32 {
        self.epsilon
    }

    /// Normalises one observation row into `out` (both of length [`Self::len`]).
    #[inline]
    pub fn normalize_row(&self, row: &[f32], out: &mut [f32]) {
        for (((o, &x), &m), &d) in out.iter_mut().zip(row).zip(&self.mean).zip(&self.denominator) {
            *o = ((x - m) / d).clamp(-self.clip, self.clip);
        }
    }
}

/// sqrt(var + ε) in f32, the one definition shared with the learner's normaliser.
pub fn normalizer_denominator(var: &[f32], epsilon: f32) -> Vec<f32> {
    var.iter().map(|v| (v + epsilon).sqrt()).collect()
}
