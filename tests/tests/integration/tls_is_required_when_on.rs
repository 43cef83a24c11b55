//! A coordinator served with TLS answers only clients that speak TLS and trust its certificate:
//! `hover status` with `--tls-ca` succeeds; without it, over `http://`, or with a CA on an `http://`
//! address it fails saying what to change. Bad TLS files stop the server before it listens, naming the file.

use std::path::Path;
use std::process::{Command, Output};
use std::time::Duration;

use hover_tests::{binary, logs, wait_for_with, LocalRun, TestCertificate, TINY_CONFIG, TOKEN};

/// `hover ARGS…` with the TLS environment variables cleared, so that only the flags count.
fn hover(args: &[&str]) -> Output {
    let mut command = Command::new(binary("hover"));
    for variable in ["HOVER_TLS_CERT", "HOVER_TLS_KEY", "HOVER_TLS_CA", "HOVER_TLS_DOMAIN"] {
        command.env_remove(variable);
    }
    command
        .env(logs::FORMAT_VARIABLE, "json")
        .args(args)
        .output()
        .expect("running hover")
}

fn hover_status(address: &str, extra: &[&str]) -> Output {
    let mut args = vec!["status", "--coordinator", address, "--token", TOKEN];
    args.extend_from_slice(extra);
    hover(&args)
}

fn text(output: &Output) -> String {
    format!(
        "exit {:?}\nstdout:\n{}\nstderr:\n{}",
        output.status.code(),
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    )
}

#[test]
fn status_needs_https_and_the_ca_once_the_coordinator_serves_tls() {
    let run = LocalRun::with_tls(TINY_CONFIG);
    let _coordinator = run.coordinator();
    let up = wait_for_with(&run.address(), &run.client_tls(), Duration::from_secs(60), |_| true);
    assert!(
        up.is_some(),
        "the coordinator did not answer over TLS{}",
        run.logs_text()
    );
    let https = run.address();
    assert!(https.starts_with("https://"), "{https}");
    let http = format!("http://127.0.0.1:{}", run.coordinator_port);
    let ca = run.tls.as_ref().expect("a TLS run").cert.display().to_string();

    let trusted = hover_status(&https, &["--tls-ca", &ca]);
    assert!(trusted.status.success(), "{}", text(&trusted));
    assert!(
        String::from_utf8_lossy(&trusted.stdout).contains("run tiny-"),
        "{}",
        text(&trusted)
    );

    // The same name checked explicitly (the certificate carries the IP address 127.0.0.1).
    let named = hover_status(&https, &["--tls-ca", &ca, "--tls-domain", "127.0.0.1"]);
    assert!(named.status.success(), "{}", text(&named));

    let untrusted = hover_status(&https, &[]);
    assert!(!untrusted.status.success(), "{}", text(&untrusted));
    let message = String::from_utf8_lossy(&untrusted.stderr);
    assert!(
        message.contains("certificate") && message.contains("--tls-ca"),
        "{}",
        text(&untrusted)
    );

    let wrong_name = hover_status(&https, &["--tls-ca", &ca, "--tls-domain", "coordinator.example"]);
    assert!(!wrong_name.status.success(), "{}", text(&wrong_name));
    assert!(
        String::from_utf8_lossy(&wrong_name.stderr).contains("--tls-domain"),
        "{}",
        text(&wrong_name)
    );

    let plain = hover_status(&http, &[]);
    assert!(!plain.status.success(), "{}", text(&plain));
    assert!(
        String::from_utf8_lossy(&plain.stderr).contains("https://"),
        "{}",
        text(&plain)
    );

    let plain_with_ca = hover_status(&http, &["--tls-ca", &ca]);
    assert!(!plain_with_ca.status.success(), "{}", text(&plain_with_ca));
    assert!(
        String::from_utf8_lossy(&plain_with_ca.stderr).contains("is a plain-text (http://) address"),
        "{}",
        text(&plain_with_ca)
    );
}

fn serve_with(dir: &Path, tls: &[&str]) -> Output {
    let run_dir = dir.join("run").display().to_string();
    let mut args = vec![
        "coordinator",
        "serve",
        "--run-dir",
        &run_dir,
        "--listen",
        "127.0.0.1:0",
        "--token",
        TOKEN,
    ];
    args.extend_from_slice(tls);
    hover(&args)
}

#[test]
fn bad_tls_files_stop_the_coordinator_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let certificate = TestCertificate::generate(dir.path());
    let cert = certificate.cert.display().to_string();
    let key = certificate.key.display().to_string();
    let garbage = dir.path().join("garbage.pem");
    std::fs::write(&garbage, "not PEM at all\n").unwrap();
    let garbage = garbage.display().to_string();
    let missing = dir.path().join("missing.pem").display().to_string();

    let cases: [(&[&str], String); 4] = [
        (
            &["--tls-cert", &garbage, "--tls-key", &key],
            format!("{garbage} holds no PEM certificate"),
        ),
        (
            &["--tls-cert", &cert, "--tls-key", &cert],
            format!("{cert} holds no PEM private key"),
        ),
        (
            &["--tls-cert", &missing, "--tls-key", &key],
            format!("reading {missing}"),
        ),
        (&["--tls-cert", &cert], "give both or neither".to_string()),
    ];
    for (flags, expected) in cases {
        let output = serve_with(dir.path(), flags);
        assert!(!output.status.success(), "{flags:?}: {}", text(&output));
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(
            stderr.contains(&expected),
            "{flags:?}: expected {expected:?} in {}",
            text(&output)
        );
        assert!(
            logs::find(&logs::events(&stderr), "listening").is_none(),
            "{flags:?}: {}",
            text(&output)
        );
    }
}
