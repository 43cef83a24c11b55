//! Networks, PPO and DAgger. The only crate that links libtorch.
