//! Names of the files that several processes write and read: in a checkpoint, a run directory, a
//! deployable policy set.

/// A policy's weights in `hover_core::policy`'s safetensors format.
pub const POLICY_FILE: &str = "policy.safetensors";
/// The resolved run configuration (TOML).
pub const RUN_CONFIG_FILE: &str = "config.toml";
/// The environment spec (protobuf) a policy was trained against.
pub const ENV_SPEC_FILE: &str = "env_spec.pb";
