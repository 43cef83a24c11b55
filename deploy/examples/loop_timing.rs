//! Measures the fixed-rate loop's timing on this machine against a naive `sleep(period)` loop, in the
//! same run: mean period, jitter, and drift (how far the last tick is from `start + k · period`).
//!
//! `cargo run -p hover-deploy --release --example loop_timing -- [ticks] [period_ms] [spin_us]`

use std::time::{Duration, Instant};

use hover_deploy::timing::{FixedRateLoop, LoopTimingStats, TickTiming};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let arg = |i: usize, default: f64| args.get(i).and_then(|a| a.parse().ok()).unwrap_or(default);
    let ticks = arg(0, 250.0) as u64;
    let period = Duration::from_secs_f64(arg(1, 20.0) / 1e3);
    let spin = Duration::from_secs_f64(arg(2, 300.0) / 1e6);
    let work = Duration::from_micros(500);

    let mut fixed = FixedRateLoop::new(period, spin);
    let mut stats = LoopTimingStats::new(period.as_secs_f64());
    let mut last_offset = 0.0;
    for _ in 0..ticks {
        let wake = fixed.wait();
        let start = fixed.seconds_at(wake.woke_at);
        busy(work);
        stats.record(TickTiming {
            start,
            lateness: wake.woke_at.saturating_duration_since(wake.deadline).as_secs_f64(),
            inference: work.as_secs_f64(),
            work: wake.woke_at.elapsed().as_secs_f64(),
            missed_deadlines: wake.missed,
        });
        last_offset = start - wake.index as f64 * period.as_secs_f64();
    }
    let fixed_report = stats.report();

    let start = Instant::now();
    let mut naive = LoopTimingStats::new(period.as_secs_f64());
    let mut naive_offset = 0.0;
    for k in 0..ticks {
        let woke = start.elapsed().as_secs_f64();
        busy(work);
        naive.record(TickTiming {
            start: woke,
            lateness: 0.0,
            inference: work.as_secs_f64(),
            work: start.elapsed().as_secs_f64() - woke,
            missed_deadlines: 0,
        });
        naive_offset = woke - k as f64 * period.as_secs_f64();
        std::thread::sleep(period);
    }
    let naive_report = naive.report();

    println!(
        "fixed-rate loop: {fixed_report}; last tick {:.1} µs after its deadline",
        last_offset * 1e6
    );
    println!(
        "naive sleep loop: {naive_report}; last tick {:.1} µs after k · period",
        naive_offset * 1e6
    );
    println!(
        "ratios fixed/naive: jitter std {:.2}, drift {:.3}",
        fixed_report.jitter_std / naive_report.jitter_std,
        last_offset / naive_offset
    );
}

/// Stands in for the policy's forward pass.
fn busy(d: Duration) {
    let until = Instant::now() + d;
    while Instant::now() < until {
        std::hint::spin_loop();
    }
}
