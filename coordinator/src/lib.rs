//! The coordinator service (`hover coordinator serve`): run and phase scheduling, registry, checkpoint
//! store, and the evaluation files the runs write.

pub mod checkpoints;
pub mod evaluation;
pub mod runtime;
