//! A command mask: one bit per command element, on where the element is tracked.

use serde::{Deserialize, Serialize};

use crate::validation::{check_len, ValidationError};

#[derive(Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct CommandMask {
    bits: Vec<bool>,
}

impl CommandMask {
    /// All bits off.
    pub fn none(num_elements: usize) -> CommandMask {
        CommandMask {
            bits: vec![false; num_elements],
        }
    }

    /// All bits on: the oracle's full command.
    pub fn all(num_elements: usize) -> CommandMask {
        CommandMask {
            bits: vec![true; num_elements],
        }
    }

    pub fn from_bits(bits: Vec<bool>) -> CommandMask {
        CommandMask { bits }
    }

    /// A mask from its 0/1 float form, as it appears in observations; any value other than 0 or 1 is an error.
    pub fn from_f32(values: &[f32]) -> Result<CommandMask, ValidationError> {
        let bits = values
            .iter()
            .enumerate()
            .map(|(i, &v)| match v {
                0.0 => Ok(false),
                1.0 => Ok(true),
                _ => Err(ValidationError::invalid(
                    format!("mask[{i}]"),
                    format!("{v} is neither 0 nor 1"),
                )),
            })
            .collect::<Result<_, _>>()?;
        Ok(CommandMask { bits })
    }

    pub fn len(&self) -> usize {
        self.bits.len()
    }

    pub fn is_empty(&self) -> bool {
        self.bits.is_empty()
    }

    /// True when no element is on.
    pub fn is_all_off(&self) -> bool {
        !self.bits.iter().any(|&b| b)
    }

    pub fn count_on(&self) -> usize {
        self.bits.iter().filter(|&&b| b).count()
    }

    pub fn get(&self, element: usize) -> bool {
        self.bits.get(element).copied().unwrap_or(false)
    }

    pub fn set(&mut self, element: usize, on: bool) {
        if let Some(b) = self.bits.get_mut(element) {
            *b = on;
        }
    }

    pub fn bits(&self) -> impl Iterator<Item = bool> + '_ {
        self.bits.iter().copied()
    }

    pub fn as_slice(&self) -> &[bool] {
        &self.bits
    }

    /// Writes the mask as 0.0/1.0 floats (its form in the student observation).
    pub fn write_f32(&self, out: &mut [f32]) -> Result<(), ValidationError> {
        check_len("mask output", self.bits.len(), out.len())?;
        for (dst, &b) in out.iter_mut().zip(&self.bits) {
            *dst = if b { 1.0 } else { 0.0 };
        }
        Ok(())
    }
}
