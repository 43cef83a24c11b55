//! The coordinator crate's integration tests: one module per behaviour, in one test binary (one link,
//! one set of monomorphised dependencies).

mod checkpoints;
mod evaluation_rpcs_check_what_arrives;
