//! Scripted mode timelines: parsed from TOML, validated (known modes, start at 0, strictly increasing
//! times), errors naming the file, line and field.

use hover_core::command::NamedMode;
use hover_deploy::timeline::{Timeline, TimelineError};

const SCRIPT: &str = r#"
end = 12.0

[[segment]]
start = 0.0
mode = "HumanPlus"

[[segment]]
start = 4
mode = "left_hand"

[[segment]]
start = 8.5
mode = "omnih2o"
"#;

#[test]
fn a_script_gives_the_mode_at_each_time() {
    let timeline = Timeline::from_toml_str(SCRIPT, "switch.toml").unwrap();
    assert_eq!(timeline.segments().len(), 3);
    assert_eq!(timeline.end(), Some(12.0));
    let at = |t| timeline.mode_at(t);
    assert_eq!(at(0.0), Some(NamedMode::HumanPlus));
    assert_eq!(at(3.999), Some(NamedMode::HumanPlus));
    assert_eq!(at(4.0), Some(NamedMode::LeftHand));
    assert_eq!(at(8.5), Some(NamedMode::OmniH2o));
    assert_eq!(at(11.99), Some(NamedMode::OmniH2o));
    assert_eq!(at(12.0), None);
    assert_eq!(at(-1.0), Some(NamedMode::HumanPlus));
}

#[test]
fn every_mode_name_parses_in_any_case() {
    for name in [
        "ExBody",
        "HumanPlus",
        "H2O",
        "OmniH2O",
        "left_hand",
        "RIGHT_HAND",
        "two_hands",
        "head",
        "full",
    ] {
        let text = format!("[[segment]]\nstart = 0.0\nmode = \"{name}\"\n");
        let timeline = Timeline::from_toml_str(&text, "t.toml").unwrap();
        assert!(timeline.mode_at(0.0).unwrap().name().eq_ignore_ascii_case(name));
    }
}

fn invalid(text: &str) -> (usize, String, String) {
    match Timeline::from_toml_str(text, "t.toml") {
        Err(TimelineError::Invalid {
            file,
            line,
            field,
            message,
        }) => {
            assert_eq!(file, "t.toml");
            (line, field, message)
        }
        other => panic!("expected a validation error, got {other:?}"),
    }
}

#[test]
fn an_unknown_mode_names_its_line_and_field() {
    let text = "[[segment]]\nstart = 0.0\nmode = \"humanplus\"\n\n[[segment]]\nstart = 2.0\nmode = \"jetpack\"\n";
    let (line, field, message) = invalid(text);
    assert_eq!((line, field.as_str()), (7, "segment[1].mode"));
    assert!(message.contains("jetpack") && message.contains("omnih2o"), "{message}");
}

#[test]
fn times_must_increase_strictly() {
    let text = "[[segment]]\nstart = 0.0\nmode = \"head\"\n[[segment]]\nstart = 3.0\nmode = \"full\"\n[[segment]]\nstart = 3.0\nmode = \"h2o\"\n";
    let (line, field, _) = invalid(text);
    assert_eq!((line, field.as_str()), (8, "segment[2].start"));
}

#[test]
fn the_first_segment_starts_at_zero() {
    let (line, field, _) = invalid("[[segment]]\nstart = 1.0\nmode = \"head\"\n");
    assert_eq!((line, field.as_str()), (2, "segment[0].start"));
}

#[test]
fn the_end_comes_after_the_last_start() {
    let (line, field, _) =
        invalid("end = 1.0\n[[segment]]\nstart = 0.0\nmode = \"head\"\n[[segment]]\nstart = 2.0\nmode = \"full\"\n");
    assert_eq!((line, field.as_str()), (1, "end"));
    let (_, field, _) = invalid("end = nan\n[[segment]]\nstart = 0.0\nmode = \"head\"\n");
    assert_eq!(field, "end");
}

#[test]
fn malformed_files_and_unknown_fields_are_parse_errors_with_a_line() {
    for text in [
        "[[segment]]\nstart = 0.0\nmode = \"head\"\nduration = 3\n",
        "[[segment]]\nstart = \"soon\"\nmode = \"head\"\n",
        "[[segment]]\nstart = 0.0\n",
        "[[segment]\nstart = 0.0\n",
    ] {
        match Timeline::from_toml_str(text, "t.toml") {
            Err(TimelineError::Parse { file, message }) => {
                assert_eq!(file, "t.toml");
                assert!(message.contains("line"), "{message}");
            }
            other => panic!("{text:?}: expected a parse error, got {other:?}"),
        }
    }
}

#[test]
fn an_empty_timeline_is_rejected() {
    assert!(matches!(
        Timeline::from_toml_str("", "t.toml"),
        Err(TimelineError::Empty { .. })
    ));
}

#[test]
fn a_timeline_file_is_read_and_a_missing_one_is_named() {
    let path = std::env::temp_dir().join(format!("hover_timeline_{}.toml", std::process::id()));
    std::fs::write(&path, SCRIPT).unwrap();
    let timeline = Timeline::from_file(&path).unwrap();
    std::fs::remove_file(&path).unwrap();
    assert_eq!(timeline.mode_at(9.0), Some(NamedMode::OmniH2o));
    let err = Timeline::from_file(&path).unwrap_err().to_string();
    assert!(
        err.contains(&path.display().to_string()) && err.contains("cannot read"),
        "{err}"
    );
}
