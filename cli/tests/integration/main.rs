//! The `hover` command line's integration tests: one module per behaviour, in one test binary (one link,
//! one set of monomorphised dependencies).

mod data_cli;
mod eval_report_cli;
mod set_overrides_cli;
