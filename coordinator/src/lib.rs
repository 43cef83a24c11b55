//! Run and phase scheduling, registry, checkpoint store.

pub mod checkpoints;
pub mod runtime;
