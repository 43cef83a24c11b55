//! Observation noise: uniform noise of a configured amplitude on named slices of a layout.

use std::collections::BTreeMap;
use std::ops::Range;

use rand::Rng;

use crate::symmetric_noise;
use crate::validation::{check_len, check_non_negative, ValidationError};

use super::layout::{all_finite, ObsLayout};

/// Per-slice noise amplitudes resolved against one layout; `x += scale · U(−1, 1)` entry by entry.
#[derive(Clone, Debug, PartialEq)]
pub struct ObsNoise {
    len: usize,
    /// Each noisy slice: its name, where it lies and its amplitude.
    ranges: Vec<(String, Range<usize>, f32)>,
}

impl ObsNoise {
    /// No noise on any slice.
    pub fn none(layout: &ObsLayout) -> ObsNoise {
        ObsNoise {
            len: layout.len(),
            ranges: Vec::new(),
        }
    }

    /// `scales` maps slice names of `layout` to amplitudes; names the layout lacks are an error.
    pub fn new(layout: &ObsLayout, scales: &BTreeMap<String, f64>) -> Result<ObsNoise, ValidationError> {
        let mut ranges = Vec::new();
        for (name, &scale) in scales {
            let field = format!("randomization.observation_noise.scales.{name}");
            check_non_negative(&field, scale)?;
            let range = layout.range(name).ok_or_else(|| {
                ValidationError::invalid(&field, format!("layout '{}' has no slice '{name}'", layout.name))
            })?;
            if scale > 0.0 {
                ranges.push((name.clone(), range, scale as f32));
            }
        }
        Ok(ObsNoise {
            len: layout.len(),
            ranges,
        })
    }

    /// [`new`](Self::new) in place: where the same slices are noisy as before, every one of them (an
    /// environment's episodes draw new amplitudes for the configured slices), only the amplitudes change.
    pub fn set(&mut self, layout: &ObsLayout, scales: &BTreeMap<String, f64>) -> Result<(), ValidationError> {
        let same_slices = self.len == layout.len()
            && scales.len() == self.ranges.len()
            && scales
                .iter()
                .zip(&self.ranges)
                .all(|((name, &scale), (kept, _, _))| name == kept && scale.is_finite() && scale > 0.0);
        if !same_slices {
            *self = ObsNoise::new(layout, scales)?;
            return Ok(());
        }
        for ((_, _, amplitude), &scale) in self.ranges.iter_mut().zip(scales.values()) {
            *amplitude = scale as f32;
        }
        Ok(())
    }

    pub fn is_none(&self) -> bool {
        self.ranges.is_empty()
    }

    /// Adds the noise to an observation of the layout, and checks that what it changed is still finite
    /// (a value within the noise of `f32::MAX` overflows), so that a finite observation stays finite.
    pub fn apply<R: Rng + ?Sized>(&self, obs: &mut [f32], rng: &mut R) -> Result<(), ValidationError> {
        check_len("noisy observation", self.len, obs.len())?;
        for (name, range, scale) in &self.ranges {
            let values = &mut obs[range.clone()];
            symmetric_noise::for_each_f32(rng, values.len(), |i, u| values[i] += scale * u);
            if !all_finite(values) {
                return Err(ValidationError::invalid(
                    format!("noisy observation slice '{name}'"),
                    "a value is not finite after the noise",
                ));
            }
        }
        Ok(())
    }
}
