//! Service-level behaviour of the protocol's guards, over real gRPC connections on loopback.
//!
//! The services here implement only what each behaviour needs, through the protocol crate's real guards
//! (authentication, size limits, chunk reassembly, spec check, trajectory validation); every other method
//! keeps the generated `UNIMPLEMENTED` default.

mod common;

mod auth_refuses_missing_or_wrong_token;
mod chunked_transfer_round_trip;
mod env_spec_mismatch_refused;
mod malformed_chunks_refused;
mod oversized_messages_refused;
mod tls;
