//! What can go wrong in an evaluation.

use hover_core::policy::PolicyError;
use hover_core::validation::ValidationError;

use crate::env::EnvError;

#[derive(Debug, thiserror::Error)]
pub enum EvalError {
    #[error("environment: {0}")]
    Env(#[from] EnvError),
    #[error("policy: {0}")]
    Policy(#[from] PolicyError),
    #[error(transparent)]
    Core(#[from] ValidationError),
    #[error("the policy takes {got} inputs and gives {actions} actions; expected the teacher observation ({teacher}) or the student observation ({student}) and {expected_actions} actions")]
    PolicyShape {
        got: usize,
        actions: usize,
        teacher: usize,
        student: usize,
        expected_actions: usize,
    },
    #[error("evaluation config: {field}: {message}")]
    Config { field: &'static str, message: String },
    #[error("evaluation unit {unit}: {message}")]
    Unit { unit: String, message: String },
    #[error("merging evaluation units: {0}")]
    Merge(String),
}
