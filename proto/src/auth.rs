//! Bearer-token authentication of every call.
//!
//! The server side compares sha256 digests of the expected and presented tokens in constant time, so
//! neither the token's content nor its length leaks through timing.

use sha2::{Digest, Sha256};
use subtle::ConstantTimeEq;
use tonic::metadata::{AsciiMetadataValue, MetadataValue};
use tonic::service::Interceptor;
use tonic::{Request, Status};

/// The metadata key that carries the token.
pub const AUTHORIZATION: &str = "authorization";
const BEARER_PREFIX: &str = "Bearer ";

/// A token that cannot be used.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub enum TokenError {
    #[error("bearer token is empty")]
    Empty,
    #[error("bearer token contains characters that are not visible ASCII (allowed: '!'..='~')")]
    NotVisibleAscii,
}

fn check_token(token: &str) -> Result<(), TokenError> {
    if token.is_empty() {
        return Err(TokenError::Empty);
    }
    if !token.bytes().all(|b| b.is_ascii_graphic()) {
        return Err(TokenError::NotVisibleAscii);
    }
    Ok(())
}

/// Server-side interceptor: refuses every request whose `authorization` metadata is not
/// `Bearer <token>` with `UNAUTHENTICATED`.
#[derive(Clone)]
pub struct RequireBearer {
    expected_digest: [u8; 32],
}

impl std::fmt::Debug for RequireBearer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("RequireBearer(..)")
    }
}

impl RequireBearer {
    /// Accepts exactly `token`.
    pub fn new(token: &str) -> Result<Self, TokenError> {
        check_token(token)?;
        Ok(Self {
            expected_digest: Sha256::digest(token.as_bytes()).into(),
        })
    }

    /// Checks the metadata of one request.
    pub fn check(&self, metadata: &tonic::metadata::MetadataMap) -> Result<(), Status> {
        let value = metadata
            .get(AUTHORIZATION)
            .ok_or_else(|| Status::unauthenticated("missing `authorization: Bearer <token>` metadata"))?;
        let presented = value
            .to_str()
            .ok()
            .and_then(|v| v.strip_prefix(BEARER_PREFIX))
            .ok_or_else(|| Status::unauthenticated("`authorization` metadata is not of the form `Bearer <token>`"))?;
        let presented_digest: [u8; 32] = Sha256::digest(presented.as_bytes()).into();
        if bool::from(presented_digest.ct_eq(&self.expected_digest)) {
            Ok(())
        } else {
            Err(Status::unauthenticated("invalid bearer token"))
        }
    }
}

impl Interceptor for RequireBearer {
    fn call(&mut self, request: Request<()>) -> Result<Request<()>, Status> {
        self.check(request.metadata())?;
        Ok(request)
    }
}

/// Client-side interceptor: adds `authorization: Bearer <token>` to every request.
#[derive(Clone)]
pub struct AttachBearer {
    value: AsciiMetadataValue,
}

impl std::fmt::Debug for AttachBearer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("AttachBearer(..)")
    }
}

impl AttachBearer {
    /// Sends `token` with every request.
    pub fn new(token: &str) -> Result<Self, TokenError> {
        check_token(token)?;
        let mut value: AsciiMetadataValue =
            MetadataValue::try_from(format!("{BEARER_PREFIX}{token}")).map_err(|_| TokenError::NotVisibleAscii)?;
        value.set_sensitive(true);
        Ok(Self { value })
    }
}

impl Interceptor for AttachBearer {
    fn call(&mut self, mut request: Request<()>) -> Result<Request<()>, Status> {
        request.metadata_mut().insert(AUTHORIZATION, self.value.clone());
        Ok(request)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn request_with(value: Option<&str>) -> Request<()> {
        let mut request = Request::new(());
        if let Some(value) = value {
            request.metadata_mut().insert(AUTHORIZATION, value.parse().unwrap());
        }
        request
    }

    #[test]
    fn attached_token_passes_the_check() {
        let mut attach = AttachBearer::new("s3cret").unwrap();
        let mut require = RequireBearer::new("s3cret").unwrap();
        let request = attach.call(Request::new(())).unwrap();
        assert!(require.call(request).is_ok());
    }

    #[test]
    fn missing_malformed_and_wrong_tokens_are_unauthenticated() {
        let mut require = RequireBearer::new("s3cret").unwrap();
        for value in [
            None,
            Some("s3cret"),
            Some("Basic s3cret"),
            Some("Bearer s3cre"),
            Some("Bearer s3cret2"),
        ] {
            let status = require.call(request_with(value)).unwrap_err();
            assert_eq!(status.code(), tonic::Code::Unauthenticated, "{value:?}");
        }
    }

    #[test]
    fn empty_or_non_ascii_tokens_are_rejected_at_construction() {
        assert_eq!(RequireBearer::new("").unwrap_err(), TokenError::Empty);
        assert_eq!(AttachBearer::new("a b").unwrap_err(), TokenError::NotVisibleAscii);
        assert_eq!(AttachBearer::new("é").unwrap_err(), TokenError::NotVisibleAscii);
    }
}
