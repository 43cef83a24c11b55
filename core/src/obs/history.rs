//! A fixed-length ring buffer of past (proprioception, action) frames for the student.

use crate::obs::layout::all_finite;
use crate::validation::{check_len, ValidationError};

/// The last `capacity` frames, each `proprio_len + action_len` floats (proprioception first). Every frame
/// is finite: a frame with a NaN or an infinity is refused.
#[derive(Clone, Debug, PartialEq)]
pub struct ProprioHistory {
    proprio_len: usize,
    action_len: usize,
    capacity: usize,
    /// The ring runs backwards: a push writes the slot before the newest, so reading the slots up from
    /// the newest (wrapping once) gives the frames newest first in at most two contiguous copies.
    data: Vec<f32>,
    /// Index of the slot holding the newest frame.
    newest: usize,
}

impl ProprioHistory {
    /// A zero-filled history.
    pub fn new(capacity: usize, proprio_len: usize, action_len: usize) -> ProprioHistory {
        ProprioHistory {
            proprio_len,
            action_len,
            capacity,
            data: vec![0.0; capacity * (proprio_len + action_len)],
            newest: 0,
        }
    }

    pub fn frame_len(&self) -> usize {
        self.proprio_len + self.action_len
    }

    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// Length of the flattened history (capacity × frame length; 25 × 63 = 1575 for the H1).
    pub fn flat_len(&self) -> usize {
        self.data.len()
    }

    /// Forgets every frame (all zeros).
    pub fn clear(&mut self) {
        self.data.fill(0.0);
        self.newest = 0;
    }

    /// Fills every slot with one frame, e.g. the initial state and a zero action at an episode's start.
    pub fn fill(&mut self, proprio: &[f32], action: &[f32]) -> Result<(), ValidationError> {
        self.check(proprio, action)?;
        for slot in 0..self.capacity {
            self.write_slot(slot, proprio, action);
        }
        self.newest = 0;
        Ok(())
    }

    /// Adds the newest frame, dropping the oldest.
    pub fn push(&mut self, proprio: &[f32], action: &[f32]) -> Result<(), ValidationError> {
        self.check(proprio, action)?;
        if self.capacity == 0 {
            return Ok(());
        }
        self.newest = (self.newest + self.capacity - 1) % self.capacity;
        self.write_slot(self.newest, proprio, action);
        Ok(())
    }

    /// Frame `age` (0 = newest).
    pub fn frame(&self, age: usize) -> Option<&[f32]> {
        if age >= self.capacity {
            return None;
        }
        let slot = (self.newest + age) % self.capacity;
        let len = self.frame_len();
        Some(&self.data[slot * len..(slot + 1) * len])
    }

    /// Writes the frames newest first into `out` (length [`Self::flat_len`]).
    pub fn write_newest_first(&self, out: &mut [f32]) -> Result<(), ValidationError> {
        check_len("history output", self.flat_len(), out.len())?;
        // Slots `newest..` hold the newest frames in order, slots `..newest` the oldest.
        let (oldest, newest) = self.data.split_at(self.newest * self.frame_len());
        let (first, rest) = out.split_at_mut(newest.len());
        first.copy_from_slice(newest);
        rest.copy_from_slice(oldest);
        Ok(())
    }

    fn check(&self, proprio: &[f32], action: &[f32]) -> Result<(), ValidationError> {
        check_frame(self.proprio_len, self.action_len, proprio, action)
    }

    fn write_slot(&mut self, slot: usize, proprio: &[f32], action: &[f32]) {
        let len = self.frame_len();
        let dst = &mut self.data[slot * len..(slot + 1) * len];
        dst[..self.proprio_len].copy_from_slice(proprio);
        dst[self.proprio_len..].copy_from_slice(action);
    }
}

/// Errors unless a history frame's parts have their lengths and are finite.
pub(crate) fn check_frame(
    proprio_len: usize,
    action_len: usize,
    proprio: &[f32],
    action: &[f32],
) -> Result<(), ValidationError> {
    check_len("history proprioception", proprio_len, proprio.len())?;
    check_len("history action", action_len, action.len())?;
    for (field, values) in [("history proprioception", proprio), ("history action", action)] {
        if !all_finite(values) {
            return Err(ValidationError::invalid(field, "a value is not finite"));
        }
    }
    Ok(())
}
