//! The tiny run with each role on its own host: coordinator, learner and actor each in a network
//! namespace of their own, joined by point-to-point veth links, as on three machines. The test talks to
//! the coordinator over a fourth link, as an operator's machine would. It needs root, `ip netns` and the
//! right to create namespaces and veth links; it says so and passes without running where any is missing.

use std::path::Path;
use std::process::Command;
use std::time::Duration;

use hover_core::skipped_tests::report_skip;
use hover_proto::RunStatus;
use hover_tests::{binary, logs_text, run_status, wait_for, Process, TINY_CONFIG, TOKEN};

/// Namespaces and links made for the test, removed when dropped (deleting a namespace removes the veth
/// ends inside it, and with them their peers).
struct Hosts {
    namespaces: Vec<String>,
    root_links: Vec<String>,
}

impl Drop for Hosts {
    fn drop(&mut self) {
        for link in &self.root_links {
            let _ = ip(&["link", "del", link]);
        }
        for ns in &self.namespaces {
            let _ = ip(&["netns", "del", ns]);
        }
    }
}

fn ip(args: &[&str]) -> Result<(), String> {
    let out = Command::new("ip")
        .args(args)
        .output()
        .map_err(|e| format!("ip {}: {e}", args.join(" ")))?;
    if out.status.success() {
        Ok(())
    } else {
        Err(format!(
            "ip {}: {}",
            args.join(" "),
            String::from_utf8_lossy(&out.stderr).trim()
        ))
    }
}

fn in_ns(ns: &str, args: &[&str]) -> Result<(), String> {
    let mut full = vec!["netns", "exec", ns];
    full.extend_from_slice(args);
    ip(&full)
}

/// Why the test cannot run here, if it cannot.
fn unavailable() -> Option<String> {
    // SAFETY: geteuid has no preconditions.
    if unsafe { libc::geteuid() } != 0 {
        return Some("not running as root".into());
    }
    match Command::new("ip").arg("netns").arg("list").output() {
        Ok(out) if out.status.success() => None,
        Ok(out) => Some(format!(
            "`ip netns list` failed: {}",
            String::from_utf8_lossy(&out.stderr).trim()
        )),
        Err(e) => Some(format!("`ip` is not available: {e}")),
    }
}

/// A link between namespaces `a` and `b` (`None`: the test's own) with addresses `a_ip` and `b_ip`
/// of a /30 subnet.
fn link(hosts: &mut Hosts, name: &str, a: &str, a_ip: &str, b: Option<&str>, b_ip: &str) -> Result<(), String> {
    let (end_a, end_b) = (format!("{name}a"), format!("{name}b"));
    ip(&["link", "add", &end_a, "type", "veth", "peer", "name", &end_b])?;
    if b.is_none() {
        hosts.root_links.push(end_b.clone());
    }
    ip(&["link", "set", &end_a, "netns", a])?;
    in_ns(a, &["ip", "addr", "add", &format!("{a_ip}/30"), "dev", &end_a])?;
    in_ns(a, &["ip", "link", "set", &end_a, "up"])?;
    match b {
        Some(b) => {
            ip(&["link", "set", &end_b, "netns", b])?;
            in_ns(b, &["ip", "addr", "add", &format!("{b_ip}/30"), "dev", &end_b])?;
            in_ns(b, &["ip", "link", "set", &end_b, "up"])?;
        }
        None => {
            ip(&["addr", "add", &format!("{b_ip}/30"), "dev", &end_b])?;
            ip(&["link", "set", &end_b, "up"])?;
        }
    }
    Ok(())
}

/// Three hosts: coordinator (c), learner (l), actor (a), and the test's link to the coordinator.
fn make_hosts(tag: &str, subnet: u8) -> Result<Hosts, String> {
    let mut hosts = Hosts {
        namespaces: Vec::new(),
        root_links: Vec::new(),
    };
    for role in ["c", "l", "a"] {
        let ns = format!("hv{tag}{role}");
        ip(&["netns", "add", &ns])?;
        hosts.namespaces.push(ns.clone());
        in_ns(&ns, &["ip", "link", "set", "lo", "up"])?;
    }
    let [c, l, a] = [0, 1, 2].map(|i| hosts.namespaces[i].clone());
    let net = |host: u8| format!("10.213.{subnet}.{host}");
    link(&mut hosts, &format!("hv{tag}cl"), &c, &net(1), Some(&l), &net(2))?;
    link(&mut hosts, &format!("hv{tag}ca"), &c, &net(5), Some(&a), &net(6))?;
    link(&mut hosts, &format!("hv{tag}la"), &l, &net(9), Some(&a), &net(10))?;
    link(&mut hosts, &format!("hv{tag}ct"), &c, &net(13), None, &net(14))?;
    Ok(hosts)
}

fn spawn_in(ns: &str, name: &str, program: &Path, args: &[String], logs: &Path) -> Process {
    let mut full = vec![
        "netns".to_string(),
        "exec".to_string(),
        ns.to_string(),
        program.display().to_string(),
    ];
    full.extend_from_slice(args);
    Process::spawn(name, Path::new("ip"), &full, logs)
}

fn strings(args: &[&str]) -> Vec<String> {
    args.iter().map(|s| s.to_string()).collect()
}

#[test]
fn tiny_run_completes_with_each_role_on_its_own_host() {
    if let Some(reason) = unavailable() {
        report_skip(
            "roles_in_network_namespaces",
            &format!("each role in its own network namespace needs root and `ip netns`: {reason}"),
        );
        return;
    }
    let pid = std::process::id();
    let tag = format!("{}", pid % 10_000);
    // Root inside a container may still lack the capabilities namespaces and veth links need.
    let hosts = match make_hosts(&tag, (pid % 250) as u8) {
        Ok(hosts) => hosts,
        Err(reason) => {
            report_skip(
                "roles_in_network_namespaces",
                &format!("could not set up a network namespace per role: {reason}"),
            );
            return;
        }
    };
    let [c, l, a] = [0, 1, 2].map(|i| hosts.namespaces[i].clone());
    let subnet = pid % 250;
    let dir = tempfile::tempdir().unwrap();
    let logs = dir.path().join("logs");
    std::fs::create_dir_all(&logs).unwrap();
    let config = dir.path().join("run.toml");
    std::fs::write(&config, TINY_CONFIG).unwrap();
    let run_dir = dir.path().join("run").display().to_string();
    let port = 50051;

    let _coordinator = spawn_in(
        &c,
        "coordinator",
        &binary("hover"),
        &strings(&[
            "coordinator",
            "serve",
            "--config",
            &config.display().to_string(),
            "--run-dir",
            &run_dir,
            "--listen",
            &format!("0.0.0.0:{port}"),
            "--token",
            TOKEN,
            "--heartbeat-ms",
            "200",
        ]),
        &logs,
    );
    // The learner reaches the coordinator over their link and advertises its address on the actor's.
    let _learner = spawn_in(
        &l,
        "learner",
        &binary("hover-learner"),
        &strings(&[
            "--coordinator",
            &format!("http://10.213.{subnet}.1:{port}"),
            "--token",
            TOKEN,
            "--listen",
            "0.0.0.0:50052",
            "--advertise",
            &format!("http://10.213.{subnet}.9:50052"),
            "--out",
            &dir.path().join("learner").display().to_string(),
            "--instance-id",
            "learner",
        ]),
        &logs,
    );
    let _actor = spawn_in(
        &a,
        "actor-0",
        &binary("hover-actor"),
        &strings(&[
            "--coordinator",
            &format!("http://10.213.{subnet}.5:{port}"),
            "--token",
            TOKEN,
            "--instance-id",
            "netns-actor",
        ]),
        &logs,
    );

    let operator_view = format!("http://10.213.{subnet}.13:{port}");
    let done = wait_for(&operator_view, Duration::from_secs(180), |s| {
        matches!(run_status(s), RunStatus::Completed | RunStatus::Failed)
    });
    let log_text = || logs_text(&logs);
    let done = done.unwrap_or_else(|| panic!("the run did not finish in time{}", log_text()));
    assert_eq!(run_status(&done), RunStatus::Completed, "{}", log_text());
    let learner_log = std::fs::read_to_string(logs.join("learner.log")).unwrap_or_default();
    assert!(
        learner_log.contains(&format!("10.213.{subnet}.9:50052")),
        "the learner advertised its address on the actor's link{}",
        log_text()
    );
    assert!(
        std::path::Path::new(&run_dir).join("evaluation.json").exists(),
        "{}",
        log_text()
    );
}
