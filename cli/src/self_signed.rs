//! The certificate of `hover run --local --tls`: self-signed for 127.0.0.1 (and `localhost`), written to
//! the run directory, served by the coordinator and the learner and trusted as the CA by every client.

use std::os::unix::fs::PermissionsExt;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};

/// Where the certificate and its key were written.
pub struct CertificateFiles {
    pub cert: PathBuf,
    pub key: PathBuf,
}

/// Writes a fresh certificate and key into `dir` (the key readable by the owner only).
pub fn write_self_signed(dir: &Path) -> Result<CertificateFiles> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let certified = rcgen::generate_simple_self_signed(vec!["127.0.0.1".to_string(), "localhost".to_string()])
        .context("generating a self-signed certificate for 127.0.0.1")?;
    let files = CertificateFiles {
        cert: dir.join("cert.pem"),
        key: dir.join("key.pem"),
    };
    std::fs::write(&files.key, "").with_context(|| format!("writing {}", files.key.display()))?;
    std::fs::set_permissions(&files.key, std::fs::Permissions::from_mode(0o600))
        .with_context(|| format!("restricting {}", files.key.display()))?;
    std::fs::write(&files.key, certified.signing_key.serialize_pem())
        .with_context(|| format!("writing {}", files.key.display()))?;
    std::fs::write(&files.cert, certified.cert.pem()).with_context(|| format!("writing {}", files.cert.display()))?;
    Ok(files)
}
