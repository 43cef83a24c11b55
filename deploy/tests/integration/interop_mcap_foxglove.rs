//! A recording of `hover-deploy run` read by the `mcap` Python reader (CRCs validated, summary and
//! statistics), each message validated with `jsonschema`: against Foxglove's published JSON schema for a
//! `foxglove.*` schema name, against the schema stored in the file for the project's own messages.

use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;

use hover_tests::interop::Python;
use serde::Deserialize;

/// Prints, per topic, the schema name, how the messages were validated, their count in the file and in
/// the summary's statistics, and the first validation errors, as JSON.
const READ_AND_VALIDATE: &str = r#"
import json, os, sys
import jsonschema
from mcap.reader import make_reader

recording, published_dir = sys.argv[1:3]
topics = {}
with open(recording, "rb") as f:
    reader = make_reader(f, validate_crcs=True)
    summary = reader.get_summary()
    statistics = summary.statistics
    for schema, channel, message in reader.iter_messages():
        topic = topics.get(channel.topic)
        if topic is None:
            name = schema.name
            if name.startswith("foxglove."):
                path = os.path.join(published_dir, name.removeprefix("foxglove.") + ".json")
                with open(path) as s:
                    definition, source = json.load(s), "published"
            else:
                definition, source = json.loads(schema.data), "embedded"
            jsonschema.Draft7Validator.check_schema(definition)
            topic = topics[channel.topic] = {
                "schema": name, "source": source, "count": 0, "errors": [],
                "summary_count": statistics.channel_message_counts.get(channel.id, 0),
                "validator": jsonschema.Draft7Validator(definition),
            }
        topic["count"] += 1
        for error in topic["validator"].iter_errors(json.loads(message.data)):
            if len(topic["errors"]) < 5:
                topic["errors"].append(f"{list(error.absolute_path)}: {error.message}")
for topic in topics.values():
    del topic["validator"]
print(json.dumps({"message_count": statistics.message_count, "channels": len(summary.channels), "topics": topics}))
"#;

#[derive(Debug, Deserialize)]
struct Topic {
    schema: String,
    source: String,
    count: u64,
    summary_count: u64,
    errors: Vec<String>,
}

#[derive(Debug, Deserialize)]
struct Report {
    message_count: u64,
    channels: usize,
    topics: BTreeMap<String, Topic>,
}

#[test]
fn a_deploy_recording_reads_in_mcap_and_validates_against_foxglove_schemas() {
    let Some(python) = Python::find("a_deploy_recording_reads_in_mcap_and_validates_against_foxglove_schemas") else {
        return;
    };
    let published = python.foxglove_schemas();
    let dir = tempfile::tempdir().unwrap();
    let recording = dir.path().join("run.mcap");
    let student = Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets/policies/quickstart/student");
    let output = Command::new(env!("CARGO_BIN_EXE_hover-deploy"))
        .arg("run")
        .arg("--policy")
        .arg(&student)
        .args(["--clip", "wave_left_0", "--duration", "1", "--record"])
        .arg(&recording)
        .output()
        .unwrap();
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));

    let stdout = python.run(READ_AND_VALIDATE, &[recording.as_os_str(), published.as_os_str()]);
    let report: Report = serde_json::from_slice(&stdout).unwrap();
    assert_eq!(
        report.channels,
        report.topics.len(),
        "every channel has messages: {report:#?}"
    );
    let mut total = 0;
    for (name, topic) in &report.topics {
        assert!(topic.errors.is_empty(), "{name} ({}): {:?}", topic.schema, topic.errors);
        assert_eq!(
            topic.count, topic.summary_count,
            "{name}: messages against the summary's statistics"
        );
        let expected = if topic.schema.starts_with("foxglove.") {
            "published"
        } else {
            "embedded"
        };
        assert_eq!(topic.source, expected, "{name}");
        total += topic.count;
    }
    assert_eq!(total, report.message_count);
    let published_checked = report.topics.values().filter(|t| t.source == "published").count();
    assert!(
        published_checked >= 3,
        "transforms, scenes and joint states use Foxglove's schemas: {report:#?}"
    );
    // 50 Hz for one second.
    assert!(report.message_count >= 50, "{report:#?}");
}
