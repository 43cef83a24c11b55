//! Run and phase scheduling, registry, checkpoint store, evaluation and reports.

pub mod checkpoints;
pub mod evaluation;
pub mod report;
pub mod runtime;
