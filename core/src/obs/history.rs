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
    data: Vec<f32>,
    /// Index of the slot the next push writes (the oldest frame).
    next: usize,
}

impl ProprioHistory {
    /// A zero-filled history.
    pub fn new(capacity: usize, proprio_len: usize, action_len: usize) -> ProprioHistory {
        ProprioHistory {
            proprio_len,
            action_len,
            capacity,
            data: vec![0.0; capacity * (proprio_len + action_len)],
            next: 0,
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
        self.next = 0;
    }

    /// Fills every slot with one frame, e.g. the initial state and a zero action at an episode's start.
    pub fn fill(&mut self, proprio: &[f32], action: &[f32]) -> Result<(), ValidationError> {
        self.check(proprio, action)?;
        for slot in 0..self.capacity {
            self.write_slot(slot, proprio, action);
        }
        self.next = 0;
        Ok(())
    }

    /// Adds the newest frame, dropping the oldest.
    pub fn push(&mut self, proprio: &[f32], action: &[f32]) -> Result<(), ValidationError> {
        self.check(proprio, action)?;
        if self.capacity == 0 {
            return Ok(());
        }
        self.write_slot(self.next, proprio, action);
        self.next = (self.next + 1) % self.capacity;
        Ok(())
    }

    /// Frame `age` (0 = newest).
    pub fn frame(&self, age: usize) -> Option<&[f32]> {
        if age >= self.capacity {
            return None;
        }
        let slot = (self.next + self.capacity - 1 - age) % self.capacity;
        let len = self.frame_len();
        Some(&self.data[slot * len..(slot + 1) * len])
    }

    /// Writes the frames newest first into `out` (length [`Self::flat_len`]).
    pub fn write_newest_first(&self, out: &mut [f32]) -> Result<(), ValidationError> {
        check_len("history output", self.flat_len(), out.len())?;
        let len = self.frame_len();
        for (age, dst) in out.chunks_exact_mut(len.max(1)).enumerate().take(self.capacity) {
            if let Some(frame) = self.frame(age) {
                dst.copy_from_slice(frame);
            }
        }
        Ok(())
    }

    fn check(&self, proprio: &[f32], action: &[f32]) -> Result<(), ValidationError> {
        check_len("history proprioception", self.proprio_len, proprio.len())?;
        check_len("history action", self.action_len, action.len())?;
        for (field, values) in [("history proprioception", proprio), ("history action", action)] {
            if !all_finite(values) {
                return Err(ValidationError::invalid(field, "a value is not finite"));
            }
        }
        Ok(())
    }

    fn write_slot(&mut self, slot: usize, proprio: &[f32], action: &[f32]) {
        let len = self.frame_len();
        let dst = &mut self.data[slot * len..(slot + 1) * len];
        dst[..self.proprio_len].copy_from_slice(proprio);
        dst[self.proprio_len..].copy_from_slice(action);
    }
}
