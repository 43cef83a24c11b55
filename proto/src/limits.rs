//! Explicit message size limits, applied on both sides of every connection.
//!
//! Large payloads never rely on raising the limit: they are split into chunks that fit under it
//! ([`crate::transfer`]), and trajectory chunks are sized by [`MessageLimits::max_envs_per_chunk`].

/// Default bound on one encoded or decoded gRPC message: 4 MiB (tonic's own decoding default).
pub const DEFAULT_MAX_MESSAGE_BYTES: usize = 4 * 1024 * 1024;

/// Room left in each message for framing and the non-payload fields of a chunk message.
pub const CHUNK_OVERHEAD_BYTES: usize = 16 * 1024;

/// Smallest accepted message limit; below it no useful chunk fits.
pub const MIN_MESSAGE_BYTES: usize = 2 * CHUNK_OVERHEAD_BYTES;

/// A limit too small to carry any chunk.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
#[error("message size limit {got} bytes is below the minimum of {MIN_MESSAGE_BYTES} bytes")]
pub struct LimitTooSmall {
    /// The refused limit.
    pub got: usize,
}

/// Size bounds of one connection, applied to both decoding (what we accept) and encoding (what we send).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MessageLimits {
    max_decoding: usize,
    max_encoding: usize,
}

impl Default for MessageLimits {
    fn default() -> Self {
        Self {
            max_decoding: DEFAULT_MAX_MESSAGE_BYTES,
            max_encoding: DEFAULT_MAX_MESSAGE_BYTES,
        }
    }
}

impl MessageLimits {
    /// The same bound for both directions.
    pub fn symmetric(max_message_bytes: usize) -> Result<Self, LimitTooSmall> {
        Self::new(max_message_bytes, max_message_bytes)
    }

    /// Separate bounds for received and sent messages.
    pub fn new(max_decoding: usize, max_encoding: usize) -> Result<Self, LimitTooSmall> {
        for got in [max_decoding, max_encoding] {
            if got < MIN_MESSAGE_BYTES {
                return Err(LimitTooSmall { got });
            }
        }
        Ok(Self {
            max_decoding,
            max_encoding,
        })
    }

    /// Largest message this side accepts.
    pub fn max_decoding(&self) -> usize {
        self.max_decoding
    }

    /// Largest message this side sends.
    pub fn max_encoding(&self) -> usize {
        self.max_encoding
    }

    /// Payload bytes per data chunk such that a chunk message fits both our sending bound and a peer
    /// that uses the same limits for receiving.
    pub fn chunk_payload_bytes(&self) -> usize {
        self.max_encoding.min(self.max_decoding) - CHUNK_OVERHEAD_BYTES
    }

    /// Largest number of environments a trajectory chunk of `steps` steps may hold, given the f32 count
    /// and flag bytes of one step of one environment, so that the chunk fits under the sending bound.
    /// Returns 0 when not even one environment fits.
    pub fn max_envs_per_chunk(
        &self,
        steps: usize,
        floats_per_env_step: usize,
        bootstrap_floats_per_env: usize,
    ) -> usize {
        // Two flag bytes (terminated, truncated) per step and environment.
        let bytes_per_env = steps * (floats_per_env_step * 4 + 2) + bootstrap_floats_per_env * 4;
        let budget = self
            .max_encoding
            .min(self.max_decoding)
            .saturating_sub(CHUNK_OVERHEAD_BYTES);
        budget.checked_div(bytes_per_env).unwrap_or(0)
    }
}

/// Checks before sending that `message` fits under this side's encoding bound, with a clear
/// `OUT_OF_RANGE` naming the message. tonic enforces the same bound while encoding, but on a client its
/// refusal surfaces only as an HTTP/2 stream reset; calling this first gives the caller a readable error.
pub fn ensure_fits<M: prost::Message>(what: &str, message: &M, limits: &MessageLimits) -> Result<(), tonic::Status> {
    let size = message.encoded_len();
    if size > limits.max_encoding() {
        return Err(tonic::Status::out_of_range(format!(
            "{what}: message of {size} bytes is too large for the limit of {} bytes",
            limits.max_encoding()
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn limits_below_the_minimum_are_refused() {
        assert_eq!(MessageLimits::symmetric(1000).unwrap_err(), LimitTooSmall { got: 1000 });
        assert!(MessageLimits::new(MIN_MESSAGE_BYTES, 1).is_err());
        assert!(MessageLimits::symmetric(MIN_MESSAGE_BYTES).is_ok());
    }

    #[test]
    fn chunk_payload_leaves_room_for_framing() {
        let limits = MessageLimits::new(1 << 20, 1 << 22).unwrap();
        assert_eq!(limits.chunk_payload_bytes(), (1 << 20) - CHUNK_OVERHEAD_BYTES);
    }

    #[test]
    fn chunk_of_max_envs_encodes_under_the_limit() {
        use crate::v1::{Tensor, TrajectoryChunk};
        use prost::Message;

        let limits = MessageLimits::symmetric(256 * 1024).unwrap();
        let (steps, observation, actions) = (8u32, 91u32, 19u32);
        // Observation, actions, means, standard deviations, log-prob and reward per step and environment.
        let floats_per_env_step = (observation + 3 * actions + 2) as usize;
        let envs = limits.max_envs_per_chunk(steps as usize, floats_per_env_step, observation as usize) as u32;
        assert!(envs > 1);
        let tensor = |name: &str, shape: &[u32]| {
            Tensor::from_f32(name, shape, &vec![1.5; shape.iter().product::<u32>() as usize]).unwrap()
        };
        let chunk = |envs: u32| TrajectoryChunk {
            actor_id: "actor-12".to_string(),
            sequence: u64::MAX,
            policy_version: u64::MAX,
            steps,
            envs,
            observations: vec![tensor("student", &[steps, envs, observation])],
            bootstrap_observations: vec![tensor("student", &[envs, observation])],
            actions: Some(tensor("actions", &[steps, envs, actions])),
            action_means: Some(tensor("action_means", &[steps, envs, actions])),
            action_stds: Some(tensor("action_stds", &[steps, envs, actions])),
            log_probs: Some(tensor("log_probs", &[steps, envs])),
            rewards: Some(tensor("rewards", &[steps, envs])),
            terminated: vec![1; (steps * envs) as usize].into(),
            truncated: vec![1; (steps * envs) as usize].into(),
            ..Default::default()
        };
        assert!(chunk(envs).encoded_len() <= limits.max_encoding());
        assert!(chunk(envs + 1).encoded_len() + CHUNK_OVERHEAD_BYTES > limits.max_encoding());
    }
}
