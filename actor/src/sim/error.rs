//! Errors of the simulator: bad configuration, a robot the simulator cannot represent, bad inputs.

/// Why a simulator could not be built or an input was refused.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// A `SimConfig` field is out of range; `field` names it.
    #[error("sim config: {field}: {message}")]
    Config { field: &'static str, message: String },
    /// A `PhysicsParams` field is out of range or has the wrong length.
    #[error("physics params: {field}: {message}")]
    Params { field: &'static str, message: String },
    /// The robot model cannot be simulated (for example a body without mass).
    #[error("robot model: {0}")]
    Model(String),
    /// An input vector has the wrong length.
    #[error("{what}: expected {expected} values, got {got}")]
    Length {
        what: &'static str,
        expected: usize,
        got: usize,
    },
    /// The state's root rotation is a zero quaternion.
    #[error("state.root.rotation: a zero quaternion is no rotation")]
    ZeroRotation,
    /// An input holds a NaN or an infinity.
    #[error("{what}: {index}-th value is not finite")]
    NotFinite { what: &'static str, index: usize },
    /// The config names an engine this build does not carry.
    #[error("sim config: engine: this build has no '{0}' engine (build with `--features mujoco` after `eval \"$(scripts/setup-mujoco.sh)\"`)")]
    EngineUnavailable(super::Engine),
    /// MuJoCo refused the generated model or failed a step.
    #[error("mujoco: {0}")]
    Mujoco(String),
}
