//! The fuzzing loop: mutate a corpus member, feed it to the target, catch any panic as a crash.
//!
//! Inputs the target accepts join the corpus (up to a bound), so later mutants start from inputs that
//! passed the first checks: a cheap stand-in for coverage guidance that needs no instrumented build.

use std::cell::RefCell;
use std::panic::{self, AssertUnwindSafe};
use std::sync::Once;
use std::time::{Duration, Instant};

use crate::mutate::{mutate, Rng};
use crate::targets::Target;

/// Accepted inputs kept per target beyond its seeds.
const CORPUS_LIMIT: usize = 256;

/// When a target's run stops: after `inputs` inputs or at `time`, whichever comes first.
#[derive(Clone, Copy, Debug)]
pub struct Budget {
    pub inputs: u64,
    pub time: Option<Duration>,
}

/// An input that made the target panic.
#[derive(Clone, Debug)]
pub struct Crash {
    pub input: Vec<u8>,
    pub message: String,
}

/// What one target's run tried and found.
#[derive(Clone, Debug)]
pub struct Report {
    pub target: &'static str,
    pub inputs: u64,
    /// Inputs the parser accepted (the rest were refused with an error).
    pub accepted: u64,
    pub crashes: Vec<Crash>,
    pub elapsed: Duration,
}

thread_local! {
    /// Set while this thread runs a target, so the panic hook records instead of printing.
    static CAPTURED: RefCell<Option<String>> = const { RefCell::new(None) };
}

/// Installs (once) a panic hook that stays silent and records the message on threads running a target,
/// and prints as usual everywhere else.
fn install_panic_hook() {
    static HOOK: Once = Once::new();
    HOOK.call_once(|| {
        let default = panic::take_hook();
        panic::set_hook(Box::new(move |info| {
            let captured = CAPTURED.with(|slot| {
                let mut slot = slot.borrow_mut();
                match slot.as_mut() {
                    Some(message) => {
                        let location = info.location().map(|l| format!(" at {l}")).unwrap_or_default();
                        *message = format!("{}{location}", payload_text(info.payload()));
                        true
                    }
                    None => false,
                }
            });
            if !captured {
                default(info);
            }
        }));
    });
}

fn payload_text(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(text) = payload.downcast_ref::<&str>() {
        text.to_string()
    } else if let Some(text) = payload.downcast_ref::<String>() {
        text.clone()
    } else {
        "panic with a non-text payload".to_string()
    }
}

/// Runs `input` through `target`: `Ok(accepted)`, or the panic's message and location.
pub fn exercise(target: &Target, input: &[u8]) -> Result<bool, String> {
    install_panic_hook();
    CAPTURED.with(|slot| *slot.borrow_mut() = Some(String::new()));
    let outcome = panic::catch_unwind(AssertUnwindSafe(|| (target.exercise)(input)));
    let message = CAPTURED.with(|slot| slot.borrow_mut().take()).unwrap_or_default();
    outcome.map_err(|_| message)
}

/// Fuzzes `target` within `budget`, starting from its seeds (each seed is tried unmutated first).
pub fn fuzz(target: &Target, budget: Budget, seed: u64) -> Report {
    let started = Instant::now();
    let mut rng = Rng::new(seed ^ fnv1a(target.name.as_bytes()));
    let seeds = (target.seeds)();
    let mut corpus = seeds.clone();
    let mut report = Report {
        target: target.name,
        inputs: 0,
        accepted: 0,
        crashes: Vec::new(),
        elapsed: Duration::ZERO,
    };
    while report.inputs < budget.inputs && budget.time.is_none_or(|limit| started.elapsed() < limit) {
        let index = report.inputs as usize;
        let input = if index < seeds.len() {
            seeds[index].clone()
        } else {
            let parent = &corpus[rng.below(corpus.len())];
            let donor = &corpus[rng.below(corpus.len())];
            mutate(&mut rng, parent, donor)
        };
        report.inputs += 1;
        match exercise(target, &input) {
            Ok(true) => {
                report.accepted += 1;
                if corpus.len() < seeds.len() + CORPUS_LIMIT && index >= seeds.len() {
                    corpus.push(input);
                } else if index >= seeds.len() {
                    let replaced = seeds.len() + rng.below(CORPUS_LIMIT);
                    corpus[replaced] = input;
                }
            }
            Ok(false) => {}
            Err(message) => report.crashes.push(Crash { input, message }),
        }
    }
    report.elapsed = started.elapsed();
    report
}

/// A stable hash, so each target gets its own sequence from one user-given seed.
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |hash, &b| {
        (hash ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}
