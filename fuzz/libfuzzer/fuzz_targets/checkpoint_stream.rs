#![no_main]

use std::sync::OnceLock;

static TARGET: OnceLock<hover_fuzz::Target> = OnceLock::new();

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let target = TARGET.get_or_init(|| hover_fuzz::by_name("checkpoint_stream").expect("a target of hover-fuzz"));
    (target.exercise)(data);
});
