//! Loop timing maths on synthetic timestamps: period mean, jitter (standard deviation and largest
//! deviation from the nominal period), inference and work statistics, overruns and missed deadlines; and
//! the deadline schedule (exact offsets, no drift, skipping rather than bursting after an overrun).

use std::time::Duration;

use hover_deploy::timing::{deadline_offset, next_tick, LoopTimingStats, NextTick, RunningStats, TickTiming};

fn tick(start: f64, inference: f64, work: f64) -> TickTiming {
    TickTiming {
        start,
        lateness: 0.0,
        inference,
        work,
        missed_deadlines: 0,
    }
}

#[test]
fn periods_and_jitter_of_known_timestamps() {
    // Periods 20, 21, 19, 20, 25 ms.
    let starts = [0.0, 0.020, 0.041, 0.060, 0.080, 0.105];
    let mut stats = LoopTimingStats::new(0.02);
    for &s in &starts {
        stats.record(tick(s, 0.001, 0.004));
    }
    let report = stats.report();
    let periods = [0.020, 0.021, 0.019, 0.020, 0.025];
    let mean = periods.iter().sum::<f64>() / 5.0;
    let std = (periods.iter().map(|p| (p - mean).powi(2)).sum::<f64>() / 5.0).sqrt();
    assert_eq!(report.ticks, 6);
    assert!((report.mean_period - 0.021).abs() < 1e-12);
    assert!((report.mean_period - mean).abs() < 1e-12);
    assert!(
        (report.jitter_std - std).abs() < 1e-12,
        "{} vs {std}",
        report.jitter_std
    );
    assert!((report.jitter_max - 0.005).abs() < 1e-12);
    assert_eq!(report.overruns, 0);
}

#[test]
fn a_perfect_loop_has_no_jitter() {
    let mut stats = LoopTimingStats::new(0.02);
    for k in 0..1000 {
        stats.record(tick(100.0 + k as f64 * 0.02, 0.0, 0.0));
    }
    let report = stats.report();
    assert!(report.jitter_std < 1e-9 && report.jitter_max < 1e-9, "{report}");
    assert!((report.mean_period - 0.02).abs() < 1e-12);
}

#[test]
fn overruns_inference_and_missed_deadlines_are_counted() {
    let mut stats = LoopTimingStats::new(0.02);
    stats.record(tick(0.0, 0.002, 0.005));
    stats.record(tick(0.02, 0.018, 0.025));
    stats.record(TickTiming {
        start: 0.06,
        lateness: 0.0004,
        inference: 0.003,
        work: 0.006,
        missed_deadlines: 1,
    });
    stats.record(tick(0.08, 0.001, 0.021));
    let report = stats.report();
    assert_eq!(report.overruns, 2);
    assert_eq!(report.missed_deadlines, 1);
    assert!((report.inference_mean - 0.006).abs() < 1e-12);
    assert_eq!(report.inference_max, 0.018);
    assert_eq!(report.work_max, 0.025);
    assert!((report.lateness_mean - 0.0001).abs() < 1e-15);
    assert_eq!(report.lateness_max, 0.0004);
    assert!((report.work_mean - 0.01425).abs() < 1e-12);
    let text = report.to_string();
    assert!(text.contains("2 overruns") && text.contains("1 missed"), "{text}");
}

#[test]
fn running_stats_stay_accurate_far_from_zero() {
    // Timestamps a million seconds in, differing by microseconds: E[x²] − E[x]² would cancel to noise
    // (x² ≈ 1e12 has an ulp of 1e-4); Welford's update keeps the spread.
    let mut stats = RunningStats::default();
    let values: Vec<f64> = (0..10_000).map(|i| 1e6 + 1e-6 * ((i % 7) as f64)).collect();
    for &v in &values {
        stats.push(v);
    }
    let offsets: Vec<f64> = (0..10_000).map(|i| 1e-6 * ((i % 7) as f64)).collect();
    let mean = offsets.iter().sum::<f64>() / offsets.len() as f64;
    let std = (offsets.iter().map(|o| (o - mean).powi(2)).sum::<f64>() / offsets.len() as f64).sqrt();
    assert!((stats.std() - std).abs() / std < 1e-3, "{} vs {std}", stats.std());
    assert_eq!(stats.min(), 1e6);
    assert_eq!(stats.count(), 10_000);
}

#[test]
fn deadlines_are_exact_multiples_of_the_period() {
    let period = Duration::from_micros(20_000);
    // A year of 50 Hz ticks: no accumulated error.
    let k = 50 * 3600 * 24 * 365;
    assert_eq!(deadline_offset(period, k), Duration::from_secs(3600 * 24 * 365));
    assert_eq!(deadline_offset(period, 0), Duration::ZERO);
}

#[test]
fn an_on_time_tick_goes_to_the_next_deadline() {
    let period = Duration::from_millis(20);
    let next = next_tick(5, Duration::from_millis(107), period);
    assert_eq!(next, NextTick { index: 6, missed: 0 });
    // Finishing exactly on the next deadline is still on time.
    assert_eq!(
        next_tick(5, Duration::from_millis(120), period),
        NextTick { index: 6, missed: 0 }
    );
}

#[test]
fn an_overrun_skips_passed_deadlines_instead_of_bursting() {
    let period = Duration::from_millis(20);
    // Tick 5 (deadline 100 ms) ran until 167 ms: deadlines 120 and 140 are missed, 160 runs at once.
    assert_eq!(
        next_tick(5, Duration::from_millis(167), period),
        NextTick { index: 8, missed: 2 }
    );
}
