//! The learner's configurations, defined in `hover_core::learning` so that processes without libtorch
//! validate a run config exactly as the learner does.

pub use hover_core::learning::{
    AdamConfig, DaggerConfig, DeviceChoice, DistillationLoss, FieldError, LearningRateSchedule, NormalizerConfig,
    PpoConfig,
};
