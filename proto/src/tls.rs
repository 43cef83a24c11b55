//! TLS settings of every role, read from PEM files named on the command line.
//!
//! Servers take `--tls-cert` and `--tls-key` ([`ServerTlsArgs`]), both or neither. Clients take
//! `--tls-ca` and `--tls-domain` ([`ClientTlsArgs`]); the address's scheme decides: `https://` is TLS,
//! trusting the given CA or else the webpki roots, and `http://` is plain text, which is refused when a CA
//! or a domain was given (the operator asked for TLS). Files are read and checked up front, so a bad file
//! is refused by name before anything listens or connects.

use std::path::{Path, PathBuf};

use rustls_pki_types::pem::{self, PemObject};
use rustls_pki_types::{CertificateDer, PrivateKeyDer};
use tonic::transport::{Certificate, ClientTlsConfig, Endpoint, Identity, Server, ServerTlsConfig};

/// A TLS file or setting that cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum TlsError {
    #[error("reading {}: {source}", path.display())]
    Read { path: PathBuf, source: std::io::Error },
    #[error("{} is not valid PEM: {detail}", path.display())]
    InvalidPem { path: PathBuf, detail: String },
    #[error("{} holds no PEM certificate (a `-----BEGIN CERTIFICATE-----` block)", path.display())]
    NoCertificate { path: PathBuf },
    #[error("{} holds no PEM private key (PKCS#8, PKCS#1 or SEC1)", path.display())]
    NoPrivateKey { path: PathBuf },
    #[error("certificate {} and key {} refused: {detail}", cert.display(), key.display())]
    ServerIdentity {
        cert: PathBuf,
        key: PathBuf,
        detail: String,
    },
    #[error("CA certificate {} refused: {detail}", path.display())]
    Authority { path: PathBuf, detail: String },
    #[error("--tls-cert (HOVER_TLS_CERT) is given without --tls-key (HOVER_TLS_KEY): give both or neither")]
    CertWithoutKey,
    #[error("--tls-key (HOVER_TLS_KEY) is given without --tls-cert (HOVER_TLS_CERT): give both or neither")]
    KeyWithoutCert,
    #[error(
        "{endpoint} is a plain-text (http://) address, but TLS is configured (--tls-ca / --tls-domain): \
         use https://"
    )]
    PlaintextAddress { endpoint: String },
}

/// The server's certificate chain and private key (PEM).
#[derive(Clone)]
pub struct ServerTls {
    pub cert_pem: Vec<u8>,
    pub key_pem: Vec<u8>,
}

impl std::fmt::Debug for ServerTls {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("ServerTls(..)")
    }
}

impl ServerTls {
    /// Reads and checks a certificate chain and its private key: both PEM, and a pair the TLS stack
    /// accepts (the key matches the certificate).
    pub fn from_files(cert: &Path, key: &Path) -> Result<ServerTls, TlsError> {
        let cert_pem = read(cert)?;
        check_certificates(&cert_pem, cert)?;
        let key_pem = read(key)?;
        match PrivateKeyDer::from_pem_slice(&key_pem) {
            Ok(_) => {}
            Err(pem::Error::NoItemsFound) => return Err(TlsError::NoPrivateKey { path: key.into() }),
            Err(error) => return Err(invalid_pem(key, error)),
        }
        let tls = ServerTls { cert_pem, key_pem };
        // Building a server once runs every check the TLS stack makes, so a mismatched pair is refused here,
        // naming the files, rather than when the first client connects.
        tls.builder().map_err(|error| TlsError::ServerIdentity {
            cert: cert.into(),
            key: key.into(),
            detail: error_chain(&error),
        })?;
        Ok(tls)
    }

    /// TLS when both files are given, none when neither is.
    pub fn from_options(cert: Option<&Path>, key: Option<&Path>) -> Result<Option<ServerTls>, TlsError> {
        match (cert, key) {
            (None, None) => Ok(None),
            (Some(_), None) => Err(TlsError::CertWithoutKey),
            (None, Some(_)) => Err(TlsError::KeyWithoutCert),
            (Some(cert), Some(key)) => ServerTls::from_files(cert, key).map(Some),
        }
    }

    pub(crate) fn builder(&self) -> Result<Server, tonic::transport::Error> {
        let identity = Identity::from_pem(&self.cert_pem, &self.key_pem);
        Server::builder().tls_config(ServerTlsConfig::new().identity(identity))
    }
}

/// What a client trusts: a private CA (PEM), or the webpki roots when none is given; and the name the
/// server's certificate must carry, the address's host when none is given.
#[derive(Clone, Default)]
pub struct ClientTls {
    pub ca_pem: Option<Vec<u8>>,
    pub domain: Option<String>,
}

impl std::fmt::Debug for ClientTls {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ClientTls")
            .field("ca", &if self.ca_pem.is_some() { "given" } else { "webpki roots" })
            .field("domain", &self.domain)
            .finish()
    }
}

impl ClientTls {
    /// Reads and checks the CA file, when given.
    pub fn from_options(ca: Option<&Path>, domain: Option<&str>) -> Result<ClientTls, TlsError> {
        let ca_pem = match ca {
            None => None,
            Some(path) => {
                let pem = read(path)?;
                check_certificates(&pem, path)?;
                Endpoint::from_static("https://localhost")
                    .tls_config(ClientTlsConfig::new().ca_certificate(Certificate::from_pem(&pem)))
                    .map_err(|error| TlsError::Authority {
                        path: path.into(),
                        detail: error_chain(&error),
                    })?;
                Some(pem)
            }
        };
        Ok(ClientTls {
            ca_pem,
            domain: domain.map(str::to_string),
        })
    }

    /// True when a CA or a domain was given: the operator asked for TLS.
    pub fn is_configured(&self) -> bool {
        self.ca_pem.is_some() || self.domain.is_some()
    }

    /// The TLS configuration for connecting to `endpoint`: some for `https://`, none for `http://`
    /// (refused when TLS is configured).
    pub fn config_for(&self, endpoint: &str) -> Result<Option<ClientTlsConfig>, TlsError> {
        if !is_https(endpoint) {
            return if self.is_configured() {
                Err(TlsError::PlaintextAddress {
                    endpoint: endpoint.to_string(),
                })
            } else {
                Ok(None)
            };
        }
        let mut config = match &self.ca_pem {
            Some(pem) => ClientTlsConfig::new().ca_certificate(Certificate::from_pem(pem)),
            None => ClientTlsConfig::new().with_webpki_roots(),
        };
        if let Some(domain) = &self.domain {
            config = config.domain_name(domain);
        }
        Ok(Some(config))
    }
}

/// Whether `endpoint` names the `https` scheme.
pub fn is_https(endpoint: &str) -> bool {
    endpoint
        .get(..8)
        .is_some_and(|scheme| scheme.eq_ignore_ascii_case("https://"))
}

/// The TLS flags of a server.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct ServerTlsArgs {
    /// Serve TLS with this certificate chain (PEM); needs --tls-key.
    #[arg(long, env = "HOVER_TLS_CERT")]
    pub tls_cert: Option<PathBuf>,
    /// The private key (PEM) of --tls-cert.
    #[arg(long, env = "HOVER_TLS_KEY")]
    pub tls_key: Option<PathBuf>,
}

impl ServerTlsArgs {
    pub fn load(&self) -> Result<Option<ServerTls>, TlsError> {
        ServerTls::from_options(self.tls_cert.as_deref(), self.tls_key.as_deref())
    }
}

/// The TLS flags of a client; an `https://` address turns TLS on.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct ClientTlsArgs {
    /// Trust this CA (PEM) for https:// addresses instead of the public webpki roots.
    #[arg(long, env = "HOVER_TLS_CA")]
    pub tls_ca: Option<PathBuf>,
    /// The name the server's certificate must carry (default: the address's host).
    #[arg(long, env = "HOVER_TLS_DOMAIN")]
    pub tls_domain: Option<String>,
}

impl ClientTlsArgs {
    pub fn load(&self) -> Result<ClientTls, TlsError> {
        ClientTls::from_options(self.tls_ca.as_deref(), self.tls_domain.as_deref())
    }
}

fn read(path: &Path) -> Result<Vec<u8>, TlsError> {
    std::fs::read(path).map_err(|source| TlsError::Read {
        path: path.into(),
        source,
    })
}

fn invalid_pem(path: &Path, error: pem::Error) -> TlsError {
    TlsError::InvalidPem {
        path: path.into(),
        detail: error.to_string(),
    }
}

/// At least one certificate, and every certificate block decodes.
fn check_certificates(pem: &[u8], path: &Path) -> Result<(), TlsError> {
    let mut found = 0;
    for certificate in CertificateDer::pem_slice_iter(pem) {
        certificate.map_err(|error| invalid_pem(path, error))?;
        found += 1;
    }
    if found == 0 {
        return Err(TlsError::NoCertificate { path: path.into() });
    }
    Ok(())
}

/// An error and its sources, joined: tonic's transport errors say little at the top level.
pub fn error_chain(error: &(dyn std::error::Error + 'static)) -> String {
    let mut text = error.to_string();
    let mut source = error.source();
    while let Some(cause) = source {
        let line = cause.to_string();
        if !text.ends_with(&line) {
            text += ": ";
            text += &line;
        }
        source = cause.source();
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Files {
        _dir: tempfile::TempDir,
        cert: PathBuf,
        key: PathBuf,
        other_key: PathBuf,
        garbage: PathBuf,
        missing: PathBuf,
    }

    fn files() -> Files {
        let dir = tempfile::tempdir().unwrap();
        let certified = rcgen::generate_simple_self_signed(vec!["localhost".to_string()]).unwrap();
        let stranger = rcgen::generate_simple_self_signed(vec!["localhost".to_string()]).unwrap();
        let path = |name: &str| dir.path().join(name);
        std::fs::write(path("cert.pem"), certified.cert.pem()).unwrap();
        std::fs::write(path("key.pem"), certified.signing_key.serialize_pem()).unwrap();
        std::fs::write(path("other_key.pem"), stranger.signing_key.serialize_pem()).unwrap();
        std::fs::write(path("garbage.pem"), "not a certificate\n").unwrap();
        Files {
            cert: path("cert.pem"),
            key: path("key.pem"),
            other_key: path("other_key.pem"),
            garbage: path("garbage.pem"),
            missing: path("missing.pem"),
            _dir: dir,
        }
    }

    #[test]
    fn a_matching_pair_and_a_ca_are_accepted() {
        let f = files();
        assert!(ServerTls::from_options(Some(&f.cert), Some(&f.key)).unwrap().is_some());
        assert!(ServerTls::from_options(None, None).unwrap().is_none());
        let client = ClientTls::from_options(Some(&f.cert), None).unwrap();
        assert!(client.config_for("https://127.0.0.1:1").unwrap().is_some());
    }

    #[test]
    fn bad_server_files_are_refused_by_name() {
        let f = files();
        let cases = [
            (ServerTls::from_files(&f.missing, &f.key), "missing.pem"),
            (
                ServerTls::from_files(&f.garbage, &f.key),
                "garbage.pem holds no PEM certificate",
            ),
            (
                ServerTls::from_files(&f.cert, &f.cert),
                "cert.pem holds no PEM private key",
            ),
            (ServerTls::from_files(&f.cert, &f.other_key), "other_key.pem refused"),
        ];
        for (result, expected) in cases {
            let message = result.unwrap_err().to_string();
            assert!(message.contains(expected), "{message:?} should contain {expected:?}");
        }
    }

    #[test]
    fn cert_and_key_come_together() {
        let f = files();
        assert!(matches!(
            ServerTls::from_options(Some(&f.cert), None),
            Err(TlsError::CertWithoutKey)
        ));
        assert!(matches!(
            ServerTls::from_options(None, Some(&f.key)),
            Err(TlsError::KeyWithoutCert)
        ));
    }

    #[test]
    fn bad_ca_files_are_refused_by_name() {
        let f = files();
        let message = ClientTls::from_options(Some(&f.garbage), None).unwrap_err().to_string();
        assert!(message.contains("garbage.pem holds no PEM certificate"), "{message}");
        let message = ClientTls::from_options(Some(&f.missing), None).unwrap_err().to_string();
        assert!(message.contains("missing.pem"), "{message}");
    }

    #[test]
    fn the_scheme_decides_and_plain_text_is_refused_once_tls_is_asked_for() {
        let none = ClientTls::default();
        assert!(none.config_for("http://127.0.0.1:1").unwrap().is_none());
        assert!(none.config_for("HTTPS://example.org").unwrap().is_some());
        let named = ClientTls {
            domain: Some("coordinator".into()),
            ..Default::default()
        };
        assert!(matches!(
            named.config_for("http://127.0.0.1:1"),
            Err(TlsError::PlaintextAddress { .. })
        ));
    }
}
