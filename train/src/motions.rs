//! The reference motions of a run.

use std::sync::Arc;

use hover_core::motion::{builtin, read_library, MotionLibrary};
use hover_core::robot::RobotModel;

use crate::{MotionSource, TrainError};

/// Loads the run's motions, keeping the clips its `include` prefixes select.
pub fn load_motions(source: &MotionSource, model: &RobotModel) -> Result<Arc<MotionLibrary>, TrainError> {
    let (library, include) = match source {
        MotionSource::Builtin { include } => (builtin::library(), include),
        MotionSource::File { path, include } => (read_library(path, model)?, include),
    };
    Ok(Arc::new(library.with_prefixes(include)?))
}
