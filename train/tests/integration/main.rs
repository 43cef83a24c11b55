//! The train crate's integration tests: one module per behaviour, in one test binary (one link,
//! one set of monomorphised dependencies).

mod baseline_configs;
mod quickstart_config;
mod tensorboard_corruption_detected;
mod tensorboard_scalars_read_back;
