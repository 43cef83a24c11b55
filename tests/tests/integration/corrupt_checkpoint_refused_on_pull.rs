//! `hover checkpoints pull` refuses a truncated or altered checkpoint with a clear error, and pulls an
//! intact one with every file verified.

use std::process::Command;
use std::time::Duration;

use hover_tests::{binary, upload_checkpoint as upload, wait_for, LocalRun, TINY_CONFIG, TOKEN};

fn pull(address: &str, id: &str, out: &std::path::Path) -> std::process::Output {
    Command::new(binary("hover"))
        .args([
            "checkpoints",
            "pull",
            "--coordinator",
            address,
            "--token",
            TOKEN,
            "--id",
            id,
            "--out",
        ])
        .arg(out)
        .output()
        .unwrap()
}

#[test]
fn truncated_or_altered_checkpoints_are_refused_on_pull() {
    let run = LocalRun::new(TINY_CONFIG);
    let _coordinator = run.coordinator();
    let address = run.address();
    wait_for(&address, Duration::from_secs(30), |_| true)
        .unwrap_or_else(|| panic!("no coordinator{}", run.logs_text()));
    let runtime = tokio::runtime::Runtime::new().unwrap();
    let files = |seed: u8| {
        vec![
            ("policy.safetensors", vec![seed; 3000]),
            ("state.safetensors", vec![seed + 1; 5000]),
        ]
    };
    let intact = runtime.block_on(upload(&address, 1, &files(1)));
    let altered = runtime.block_on(upload(&address, 2, &files(3)));
    let truncated = runtime.block_on(upload(&address, 3, &files(5)));

    let store = run.run_dir().join("checkpoints");
    let path = store.join(&altered.id).join("state.safetensors");
    let mut bytes = std::fs::read(&path).unwrap();
    bytes[100] ^= 0xff;
    std::fs::write(&path, bytes).unwrap();
    let path = store.join(&truncated.id).join("policy.safetensors");
    let bytes = std::fs::read(&path).unwrap();
    std::fs::write(&path, &bytes[..1000]).unwrap();

    let out = run.dir.path().join("pulled");
    let ok = pull(&address, &intact.id, &out);
    assert!(ok.status.success(), "{}", String::from_utf8_lossy(&ok.stderr));
    assert!(String::from_utf8_lossy(&ok.stdout).contains("verified"));
    assert_eq!(
        std::fs::read(out.join(&intact.id).join("policy.safetensors")).unwrap(),
        vec![1; 3000]
    );

    for (id, file) in [
        (&altered.id, "state.safetensors"),
        (&truncated.id, "policy.safetensors"),
    ] {
        let refused = pull(&address, id, &out);
        let stderr = String::from_utf8_lossy(&refused.stderr);
        assert!(!refused.status.success(), "{id} was pulled");
        assert!(
            stderr.contains(&format!("checkpoint {id} is corrupt")) && stderr.contains(file),
            "{stderr}"
        );
        assert!(!out.join(id).exists(), "nothing of {id} is written");
    }
}
