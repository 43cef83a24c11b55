//! The reference motions of a run.

use std::sync::Arc;

use hover_core::motion::MotionLibrary;
use hover_core::robot::RobotModel;

use crate::{MotionSource, TrainError};

/// Loads the run's motions, keeping the clips its `include` prefixes select.
pub fn load_motions(source: &MotionSource, model: &RobotModel) -> Result<Arc<MotionLibrary>, TrainError> {
    Ok(source.load(model)?)
}
