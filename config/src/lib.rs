//! The run config: the environment, the algorithms, the schedule and the evaluation of a run in one
//! TOML file, with dotted `--set` overrides. `hover-train`, the learner process and the coordinator read
//! it through [`RunConfig::parse`], so a config the coordinator accepts is one the learner accepts; no
//! libtorch here.

pub mod oracle;
pub mod run;

pub use hover_core::learning::{DaggerConfig, DeviceChoice, FieldError, LearningRateSchedule, PpoConfig};
pub use oracle::{OracleConfig, PolicyObservation};
pub use run::{MotionSource, RunConfig, RunConfigError, Schedule};
