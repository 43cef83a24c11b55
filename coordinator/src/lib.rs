//! Run and phase scheduling, registry, checkpoint store.
