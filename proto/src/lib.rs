//! The HOVER wire protocol. Every message that crosses a process boundary is defined here, together with
//! the guards every role applies to them:
//!
//! - [`auth`]: bearer-token interceptors (server check in constant time, client injection);
//! - [`limits`]: explicit message size limits and the chunk size derived from them;
//! - [`transfer`]: splitting large payloads into header/data/trailer frames and reassembling them with a
//!   size bound, sequence and sha256 checks; [`receive_files`]: a checkpoint stream written straight
//!   into its files;
//! - [`env_spec`]: the environment handshake (field-by-field diff, refusal naming each difference);
//! - [`tensor`] and [`trajectory`]: packed f32 arrays and trajectory chunk validation;
//! - [`credit`]: the actor-side window of in-flight trajectory chunks driven by the learner's acks;
//! - [`tls`]: the TLS flags and PEM files of servers and clients, checked when read;
//! - [`transport`]: server and client construction with limits, authentication and optional TLS;
//! - [`listen`]: a server's socket, bound to an address or inherited from its supervisor.

pub mod auth;
pub mod credit;
pub mod env_spec;
pub mod limits;
pub mod listen;
pub mod receive_files;
pub mod tensor;
pub mod tls;
pub mod trajectory;
pub mod transfer;
pub mod transport;

/// Messages and services generated from `proto/hover.proto` (package `hover.v1`).
#[allow(clippy::all, missing_docs)]
pub mod v1 {
    tonic::include_proto!("hover.v1");
}

pub use v1::*;

/// Version of this protocol; a participant speaking another version is refused at registration.
pub const PROTOCOL_VERSION: u32 = 1;
