//! The chaos soak (see `hover_tests::chaos`): a local run with two actors, a random role SIGKILLed every
//! few seconds for ten minutes by default, then the checks. Prints the kills survived and the data lost;
//! exits non-zero when the run did not complete or anything was lost.
//!
//! ```sh
//! cargo build --release -p hover-cli -p hover-train -p hover-actor --bins
//! cargo run --release -p hover-tests --example chaos_soak -- --minutes 10 --seed 1 --interval-s 4
//! ```

use std::time::Duration;

use hover_tests::chaos::{soak, soak_config, SoakOptions};

fn main() {
    let mut args = std::env::args().skip(1);
    let (mut minutes, mut seed, mut interval_s) = (10.0f64, 1u64, 4.0f64);
    let mut out = None;
    while let Some(flag) = args.next() {
        let value = args.next().unwrap_or_else(|| panic!("{flag} needs a value"));
        match flag.as_str() {
            "--minutes" => minutes = value.parse().expect("--minutes: a number of minutes"),
            "--seed" => seed = value.parse().expect("--seed: an integer"),
            "--interval-s" => interval_s = value.parse().expect("--interval-s: a number of seconds"),
            "--out" => out = Some(std::path::PathBuf::from(value)),
            other => panic!("unknown flag {other} (expected --minutes M, --seed N, --interval-s S, --out DIR)"),
        }
    }
    let temporary = tempfile::tempdir().expect("a temporary directory");
    let dir = out.unwrap_or_else(|| temporary.path().to_path_buf());
    std::fs::create_dir_all(&dir).expect("the soak's directory");
    let kill_window = Duration::from_secs_f64(minutes * 60.0);
    let options = SoakOptions {
        config: soak_config(kill_window),
        kill_window,
        mean_interval: Duration::from_secs_f64(interval_s),
        seed,
        completion_timeout: kill_window / 2 + Duration::from_secs(180),
        dir: dir.clone(),
    };
    println!(
        "chaos soak: {minutes} min of kills every {interval_s} s on average (seed {seed}), in {}",
        dir.display()
    );
    let report = soak(&options).unwrap_or_else(|e| panic!("the soak could not run: {e}"));
    println!("{}", report.summary());
    if !report.completed || report.data_lost() > 0 || report.token_on_argv > 0 {
        std::process::exit(1);
    }
}
