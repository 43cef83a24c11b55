//! A motion clip played back as a command source: every element, every period, from the clip's frame at
//! the loop's time.

use std::convert::Infallible;

use hover_core::command::CommandLayout;
use hover_core::motion::MotionClip;
use hover_core::state::MotionFrame;

use crate::command_source::{CommandSource, ElementSample};
use crate::reference_command::reference_samples;

/// Plays a clip from the loop's time 0. A clip shorter than the run starts over from its first frame
/// (pick one whose end meets its start, or a looping one); `MotionClip::sample_into` wraps a looping clip
/// itself.
pub struct ClipPlayer {
    clip: MotionClip,
    layout: CommandLayout,
    frame: MotionFrame,
}

impl ClipPlayer {
    pub fn new(clip: MotionClip, layout: CommandLayout) -> ClipPlayer {
        let frame = clip.sample(0.0);
        ClipPlayer { clip, layout, frame }
    }

    pub fn clip(&self) -> &MotionClip {
        &self.clip
    }

    /// The clip time the player shows at loop time `t`.
    pub fn clip_time(&self, t: f64) -> f64 {
        let duration = self.clip.duration();
        if self.clip.looping || duration <= 0.0 {
            t.max(0.0)
        } else {
            t.max(0.0) % duration
        }
    }

    /// The reference at loop time `t` (also what [`CommandSource::poll`] sends).
    pub fn frame_at(&mut self, t: f64) -> &MotionFrame {
        let clip_time = self.clip_time(t);
        self.clip.sample_into(clip_time, &mut self.frame);
        &self.frame
    }
}

impl CommandSource for ClipPlayer {
    type Error = Infallible;

    fn poll(&mut self, now: f64, out: &mut Vec<ElementSample>) -> Result<(), Infallible> {
        self.frame_at(now);
        reference_samples(&self.layout, &self.frame, now, out);
        Ok(())
    }
}
