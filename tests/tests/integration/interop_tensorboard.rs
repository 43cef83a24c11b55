//! TensorBoard's own reader (`EventAccumulator`) reads `tb/<phase>/` of a tiny `hover-train` run and finds
//! every scalar of every CSV row, at the row's iteration, with the same value (as float32, the event
//! format's type), zeros included, and nothing else.

use std::collections::BTreeMap;
use std::path::Path;

use hover_tests::hover_train;
use hover_tests::interop::Python;

/// Prints `{tag: [[step, "<float32 bits as hex>"], ...]}` for the event files of one directory.
const READ_SCALARS: &str = r#"
import json, struct, sys
from tensorboard.backend.event_processing import event_accumulator

accumulator = event_accumulator.EventAccumulator(sys.argv[1], size_guidance={event_accumulator.SCALARS: 0})
accumulator.Reload()
scalars = {
    tag: [[event.step, struct.pack("<f", event.value).hex()] for event in accumulator.Scalars(tag)]
    for tag in accumulator.Tags()["scalars"]
}
print(json.dumps(scalars))
"#;

/// The TensorBoard tag of a CSV column (`hover_train::log::tensorboard_tag`): rsl_rl shows the KL under
/// `Loss/`, and the iteration is the step.
fn tag_of(column: &str) -> Option<&str> {
    match column {
        "iteration" => None,
        "Policy/mean_kl" => Some("Loss/kl"),
        other => Some(other),
    }
}

type Scalars = BTreeMap<String, Vec<(i64, f32)>>;

fn read_with_tensorboard(python: &Python, dir: &Path) -> Scalars {
    let stdout = python.run(READ_SCALARS, &[dir.as_os_str()]);
    let raw: BTreeMap<String, Vec<(i64, String)>> = serde_json::from_slice(&stdout).unwrap();
    raw.into_iter()
        .map(|(tag, events)| {
            let events = events
                .into_iter()
                .map(|(step, hex)| {
                    let bytes: Vec<u8> = (0..8)
                        .step_by(2)
                        .map(|i| u8::from_str_radix(&hex[i..i + 2], 16).unwrap())
                        .collect();
                    (step, f32::from_le_bytes([bytes[0], bytes[1], bytes[2], bytes[3]]))
                })
                .collect();
            (tag, events)
        })
        .collect()
}

/// The CSV's scalars in the same shape: per tag, (iteration, value as float32) for every row.
fn read_csv(path: &Path) -> Scalars {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let columns: Vec<&str> = lines.next().expect("a header").split(',').collect();
    assert_eq!(columns[0], "iteration");
    let mut scalars = Scalars::new();
    for line in lines {
        let cells: Vec<f64> = line.split(',').map(|c| c.parse().unwrap()).collect();
        assert_eq!(cells.len(), columns.len(), "{line}");
        for (column, value) in columns.iter().zip(&cells) {
            if let Some(tag) = tag_of(column) {
                scalars
                    .entry(tag.to_string())
                    .or_default()
                    .push((cells[0] as i64, *value as f32));
            }
        }
    }
    scalars
}

fn same_bits(a: &Scalars, b: &Scalars) -> bool {
    a.len() == b.len()
        && a.iter().zip(b).all(|((ta, ea), (tb, eb))| {
            ta == tb
                && ea.len() == eb.len()
                && ea
                    .iter()
                    .zip(eb)
                    .all(|(x, y)| x.0 == y.0 && x.1.to_bits() == y.1.to_bits())
        })
}

#[test]
fn tensorboard_reads_every_scalar_of_the_csv() {
    let Some(python) = Python::find("tensorboard_reads_every_scalar_of_the_csv") else {
        return;
    };
    let out = tempfile::tempdir().unwrap();
    let tiny = [
        "env.num_envs=2",
        "schedule.steps_per_env=4",
        "schedule.oracle_iterations=3",
        "schedule.distill_iterations=2",
        "ppo.actor_hidden=[32]",
        "ppo.critic_hidden=[32]",
        "dagger.hidden=[32]",
    ];
    hover_train(out.path(), &tiny, &[]);

    for (phase, iterations) in [("oracle", 3), ("distill", 2)] {
        let csv = read_csv(&out.path().join(format!("{phase}_progress.csv")));
        let events = read_with_tensorboard(&python, &out.path().join("tb").join(phase));
        assert!(csv.values().all(|rows| rows.len() == iterations), "{phase}: {csv:?}");
        assert!(
            csv.values().flatten().any(|(_, v)| *v == 0.0),
            "{phase}: a tiny run has zero-valued scalars, which must not go missing"
        );
        assert!(
            same_bits(&csv, &events),
            "{phase}:\nCSV {csv:?}\nTensorBoard {events:?}"
        );
    }
}
