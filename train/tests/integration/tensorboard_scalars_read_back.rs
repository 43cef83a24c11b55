//! Scalars written to a TensorBoard event file read back with their tags, steps and values, and every
//! record's checksums verify.

use hover_train::tensorboard::{crc32c, read_events, EventContent, EventWriter, FILE_VERSION};

#[test]
fn crc32c_matches_the_standard_check_value() {
    assert_eq!(crc32c(b"123456789"), 0xE306_9283);
    assert_eq!(crc32c(b""), 0);
}

#[test]
fn scalars_read_back_with_tags_steps_and_values() {
    let dir = tempfile::tempdir().unwrap();
    let mut writer = EventWriter::create(dir.path()).unwrap();
    let written: Vec<(i64, Vec<(&str, f64)>)> = vec![
        (1, vec![("Train/mean_reward", 1.5), ("Loss/kl", 0.0125)]),
        (2, vec![("Train/mean_reward", -3.25), ("Loss/kl", 1e-4)]),
        (7, vec![("Perf/total_fps", 1234.0)]),
    ];
    for (step, values) in &written {
        writer.scalars(*step, values).unwrap();
    }
    let name = writer.path().file_name().unwrap().to_string_lossy().into_owned();
    assert!(name.starts_with("events.out.tfevents."), "{name}");

    let events = read_events(writer.path()).unwrap();
    assert_eq!(events.len(), written.len() + 1);
    assert_eq!(events[0].content, Some(EventContent::FileVersion(FILE_VERSION.into())));
    for (event, (step, values)) in events[1..].iter().zip(&written) {
        assert_eq!(event.step, *step);
        assert!(event.wall_time > 1.0e9, "wall time is seconds since the epoch");
        let Some(EventContent::Summary(summary)) = &event.content else {
            panic!("event at step {step} has no summary");
        };
        let read: Vec<(&str, f32)> = summary
            .value
            .iter()
            .map(|v| (v.tag.as_str(), v.simple_value.expect("every value is a scalar")))
            .collect();
        let expected: Vec<(&str, f32)> = values.iter().map(|(t, v)| (*t, *v as f32)).collect();
        assert_eq!(read, expected);
    }
}

#[test]
fn a_second_writer_in_the_same_directory_gets_its_own_file() {
    let dir = tempfile::tempdir().unwrap();
    let first = EventWriter::create(dir.path()).unwrap();
    let second = EventWriter::create(dir.path()).unwrap();
    assert_ne!(first.path(), second.path());
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
}

/// TensorBoard ignores a `Summary.Value` whose `value` oneof is unset, and proto3 leaves a plain float
/// field out when it is zero: a curve that was zero (no episode ended yet) went missing.
#[test]
fn regression_zero_scalars_are_written_not_left_out() {
    let dir = tempfile::tempdir().unwrap();
    let mut writer = EventWriter::create(dir.path()).unwrap();
    writer
        .scalars(0, &[("Train/mean_reward", 0.0), ("Loss/kl", -0.0)])
        .unwrap();
    let events = read_events(writer.path()).unwrap();
    let Some(EventContent::Summary(summary)) = &events[1].content else {
        panic!("no summary");
    };
    for value in &summary.value {
        assert_eq!(value.simple_value, Some(0.0), "{} is present on the wire", value.tag);
    }
}
