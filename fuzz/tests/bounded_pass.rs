//! The bounded fuzz pass CI runs: every target, a fixed number of seeded mutants, no panic allowed.
//! A crash prints the target, the panic and the input's first bytes; `hover-fuzz --target NAME` with
//! the same seed reproduces it.

use hover_fuzz::{all, exercise, fuzz, Budget, Target};

/// Mutants per target: about 15 s in all for a test build.
const INPUTS: u64 = 10_000;

#[test]
fn no_parser_panics_on_mutated_input() {
    let budget = Budget {
        inputs: INPUTS,
        time: None,
    };
    let mut failures = Vec::new();
    for target in all() {
        let report = fuzz(&target, budget, 1);
        assert_eq!(report.inputs, INPUTS, "{}", target.name);
        assert!(
            report.accepted >= 1,
            "{}: not even its seeds were accepted",
            target.name
        );
        for crash in &report.crashes {
            let head: Vec<u8> = crash.input.iter().copied().take(160).collect();
            failures.push(format!(
                "{}: {} on {:?}",
                target.name,
                crash.message,
                String::from_utf8_lossy(&head)
            ));
        }
    }
    assert!(
        failures.is_empty(),
        "{} crashes:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

#[test]
fn every_seed_is_accepted() {
    for target in all() {
        for (index, seed) in (target.seeds)().iter().enumerate() {
            assert_eq!(exercise(&target, seed), Ok(true), "{} seed {index}", target.name);
        }
    }
}

fn panics_on_a_zero_byte(bytes: &[u8]) -> bool {
    assert!(!bytes.contains(&0), "zero byte");
    true
}

#[test]
fn a_panicking_parser_is_reported_with_its_message_and_input() {
    let target = Target {
        name: "panics_on_zero",
        seeds: || vec![b"abcdefgh".to_vec()],
        exercise: panics_on_a_zero_byte,
    };
    let report = fuzz(
        &target,
        Budget {
            inputs: 2_000,
            time: None,
        },
        5,
    );
    assert!(!report.crashes.is_empty(), "the mutator never produced a zero byte");
    for crash in &report.crashes {
        assert!(crash.input.contains(&0));
        assert!(crash.message.starts_with("zero byte at "), "{}", crash.message);
    }
    assert_eq!(report.accepted as usize + report.crashes.len(), 2_000);
}
