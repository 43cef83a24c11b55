//! The student's observation with its history kept in place, for the environment's per-step writes.

use crate::validation::ValidationError;

use super::history::check_frame;
use super::student::StudentLayout;

/// How many pushes the buffer takes between two moves of the kept frames, in history lengths.
const SLACK_HISTORIES: usize = 3;

/// A student observation whose history frames stay where they were written. The observation (its head,
/// then the history newest first) is a window of a longer buffer that moves one frame towards the
/// buffer's start at every push, the new frame written just before the kept ones; once the window
/// reaches the start, the kept frames move to the buffer's end, every few dozen pushes. So a step
/// writes one frame and the head instead of copying the whole history (25 frames, 6.3 KB for the H1)
/// into the observation, and the observation reads as the ring's
/// [`write_newest_first`](super::ProprioHistory::write_newest_first) would write it (tested). Like the
/// ring, it refuses a non-finite frame.
#[derive(Clone, Debug, PartialEq)]
pub struct HistoryWindow {
    head_len: usize,
    proprio_len: usize,
    action_len: usize,
    /// The history's length in floats (frames × frame length).
    history_len: usize,
    data: Vec<f32>,
    /// Where the observation starts in `data`; its newest frame starts `head_len` later.
    start: usize,
}

impl HistoryWindow {
    /// A zero observation of `layout`'s shape (its history all zeros).
    pub fn new(layout: &StudentLayout) -> HistoryWindow {
        let ring = layout.new_history();
        let (head_len, history_len) = (layout.head_len(), ring.flat_len());
        let data = vec![0.0; head_len + (1 + SLACK_HISTORIES) * history_len];
        HistoryWindow {
            head_len,
            proprio_len: layout.proprioception.len(),
            action_len: ring.frame_len() - layout.proprioception.len(),
            history_len,
            start: data.len() - layout.student.len(),
            data,
        }
    }

    /// The whole observation: the head, then the history newest first.
    pub fn observation(&self) -> &[f32] {
        &self.data[self.start..self.start + self.head_len + self.history_len]
    }

    /// The observation's head (everything before the history), to be written.
    pub fn head_mut(&mut self) -> &mut [f32] {
        &mut self.data[self.start..self.start + self.head_len]
    }

    /// The whole observation, for noise on its head's slices: whoever changes the history here changes
    /// it for every later observation too.
    pub fn observation_mut(&mut self) -> &mut [f32] {
        let len = self.head_len + self.history_len;
        &mut self.data[self.start..self.start + len]
    }

    /// Every frame of the history becomes this one (an episode's start), at the buffer's end.
    pub fn fill(&mut self, proprio: &[f32], action: &[f32]) -> Result<(), ValidationError> {
        check_frame(self.proprio_len, self.action_len, proprio, action)?;
        let history = self.data.len() - self.history_len;
        let frame_len = self.frame_len();
        for frame in self.data[history..].chunks_exact_mut(frame_len) {
            write_frame(frame, proprio, action);
        }
        self.start = history - self.head_len;
        Ok(())
    }

    /// Adds the newest frame, dropping the oldest.
    pub fn push(&mut self, proprio: &[f32], action: &[f32]) -> Result<(), ValidationError> {
        check_frame(self.proprio_len, self.action_len, proprio, action)?;
        let frame_len = self.frame_len();
        if self.history_len == 0 {
            return Ok(());
        }
        let mut newest = self.start + self.head_len;
        if newest < self.head_len + frame_len {
            // No room before the window: the frames that stay move to the buffer's end.
            let kept = self.history_len - frame_len;
            let end = self.data.len();
            self.data.copy_within(newest..newest + kept, end - kept);
            newest = end - kept;
        }
        newest -= frame_len;
        write_frame(&mut self.data[newest..newest + frame_len], proprio, action);
        self.start = newest - self.head_len;
        Ok(())
    }

    fn frame_len(&self) -> usize {
        self.proprio_len + self.action_len
    }
}

fn write_frame(frame: &mut [f32], proprio: &[f32], action: &[f32]) {
    let (p, a) = frame.split_at_mut(proprio.len());
    p.copy_from_slice(proprio);
    a.copy_from_slice(action);
}
