//! Control-loop timing: a fixed-rate loop on absolute deadlines, and the statistics of how well it kept
//! them (period, jitter, inference time, overruns).
//!
//! Deadline `k` is `start + k · period`, computed from the start and never from the previous wake-up, so
//! lateness does not accumulate into drift. A tick that ends after later deadlines have passed skips them
//! (they are counted as missed) rather than running a burst of catch-up ticks.

use std::fmt;
use std::time::{Duration, Instant};

use serde::Serialize;

/// Running count, mean, standard deviation, minimum and maximum (Welford's update: one pass, no storage,
/// no cancellation).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RunningStats {
    count: u64,
    mean: f64,
    m2: f64,
    min: f64,
    max: f64,
}

impl RunningStats {
    pub fn push(&mut self, x: f64) {
        self.count += 1;
        if self.count == 1 {
            self.min = x;
            self.max = x;
        } else {
            self.min = self.min.min(x);
            self.max = self.max.max(x);
        }
        let delta = x - self.mean;
        self.mean += delta / self.count as f64;
        self.m2 += delta * (x - self.mean);
    }

    pub fn count(&self) -> u64 {
        self.count
    }

    /// 0 when empty.
    pub fn mean(&self) -> f64 {
        self.mean
    }

    /// Population standard deviation; 0 with fewer than two values.
    pub fn std(&self) -> f64 {
        if self.count < 2 {
            0.0
        } else {
            (self.m2 / self.count as f64).sqrt()
        }
    }

    /// 0 when empty.
    pub fn min(&self) -> f64 {
        self.min
    }

    /// 0 when empty.
    pub fn max(&self) -> f64 {
        self.max
    }
}

/// The timing of one tick, in seconds on the loop's clock.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TickTiming {
    /// When the tick started (woke up).
    pub start: f64,
    /// How long after its deadline the tick woke up (0 for a loop without deadlines).
    pub lateness: f64,
    /// Time spent in the policy's forward pass.
    pub inference: f64,
    /// Time from the start to the command being written (state read, inference, filter, write).
    pub work: f64,
    /// Deadlines skipped before this tick because the previous one ran late.
    pub missed_deadlines: u64,
}

/// Accumulates loop timing.
#[derive(Clone, Debug)]
pub struct LoopTimingStats {
    nominal_period: f64,
    periods: RunningStats,
    max_deviation: f64,
    lateness: RunningStats,
    inference: RunningStats,
    work: RunningStats,
    overruns: u64,
    missed_deadlines: u64,
    last_start: Option<f64>,
}

/// What [`LoopTimingStats`] measured. Times in seconds.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TimingReport {
    pub ticks: u64,
    pub nominal_period: f64,
    pub mean_period: f64,
    /// Standard deviation of the periods between consecutive tick starts.
    pub jitter_std: f64,
    /// Largest |period − nominal period|.
    pub jitter_max: f64,
    /// Wake-up time after the deadline.
    pub lateness_mean: f64,
    pub lateness_max: f64,
    pub inference_mean: f64,
    pub inference_max: f64,
    pub work_mean: f64,
    pub work_max: f64,
    /// Ticks whose work took longer than the nominal period.
    pub overruns: u64,
    pub missed_deadlines: u64,
}

impl LoopTimingStats {
    pub fn new(nominal_period: f64) -> LoopTimingStats {
        LoopTimingStats {
            nominal_period,
            periods: RunningStats::default(),
            max_deviation: 0.0,
            lateness: RunningStats::default(),
            inference: RunningStats::default(),
            work: RunningStats::default(),
            overruns: 0,
            missed_deadlines: 0,
            last_start: None,
        }
    }

    pub fn record(&mut self, tick: TickTiming) {
        if let Some(last) = self.last_start {
            let period = tick.start - last;
            self.periods.push(period);
            self.max_deviation = self.max_deviation.max((period - self.nominal_period).abs());
        }
        self.last_start = Some(tick.start);
        self.lateness.push(tick.lateness);
        self.inference.push(tick.inference);
        self.work.push(tick.work);
        if tick.work > self.nominal_period {
            self.overruns += 1;
        }
        self.missed_deadlines += tick.missed_deadlines;
    }

    pub fn report(&self) -> TimingReport {
        TimingReport {
            ticks: self.work.count(),
            nominal_period: self.nominal_period,
            mean_period: self.periods.mean(),
            jitter_std: self.periods.std(),
            jitter_max: self.max_deviation,
            lateness_mean: self.lateness.mean(),
            lateness_max: self.lateness.max(),
            inference_mean: self.inference.mean(),
            inference_max: self.inference.max(),
            work_mean: self.work.mean(),
            work_max: self.work.max(),
            overruns: self.overruns,
            missed_deadlines: self.missed_deadlines,
        }
    }
}

impl fmt::Display for TimingReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let us = |s: f64| s * 1e6;
        write!(
            f,
            "{} ticks, period {:.1} µs (nominal {:.1}), jitter std {:.1} µs max {:.1} µs, lateness mean {:.1} µs \
             max {:.1} µs, inference mean {:.1} µs max {:.1} µs, work mean {:.1} µs max {:.1} µs, {} overruns, \
             {} missed deadlines",
            self.ticks,
            us(self.mean_period),
            us(self.nominal_period),
            us(self.jitter_std),
            us(self.jitter_max),
            us(self.lateness_mean),
            us(self.lateness_max),
            us(self.inference_mean),
            us(self.inference_max),
            us(self.work_mean),
            us(self.work_max),
            self.overruns,
            self.missed_deadlines
        )
    }
}

/// Where the next tick goes, given the last tick's index and the time elapsed since the loop's start.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct NextTick {
    pub index: u64,
    /// Deadlines passed over.
    pub missed: u64,
}

/// The tick after `last`: the next deadline if it is still ahead, otherwise the latest deadline already
/// passed (run at once), skipping the ones in between.
pub fn next_tick(last: u64, elapsed: Duration, period: Duration) -> NextTick {
    let next = last + 1;
    let passed = (elapsed.as_nanos() / period.as_nanos().max(1)) as u64;
    if passed <= next {
        NextTick { index: next, missed: 0 }
    } else {
        NextTick {
            index: passed,
            missed: passed - next,
        }
    }
}

/// `index · period`, exactly (nanoseconds, no floating point).
pub fn deadline_offset(period: Duration, index: u64) -> Duration {
    let nanos = period.as_nanos().saturating_mul(u128::from(index));
    Duration::from_nanos(u64::try_from(nanos).unwrap_or(u64::MAX))
}

/// A loop that wakes at `start + k · period`.
#[derive(Debug)]
pub struct FixedRateLoop {
    start: Instant,
    period: Duration,
    spin: Duration,
    tick: Option<u64>,
}

/// One wake-up of a [`FixedRateLoop`].
#[derive(Clone, Copy, Debug)]
pub struct Wake {
    pub index: u64,
    pub deadline: Instant,
    pub woke_at: Instant,
    pub missed: u64,
}

impl FixedRateLoop {
    /// A loop whose first deadline is now. It sleeps to `spin` before each deadline and busy-waits the
    /// rest, trading a little CPU for wake-ups that do not depend on the scheduler's timer slack; a zero
    /// `spin` only sleeps.
    pub fn new(period: Duration, spin: Duration) -> FixedRateLoop {
        FixedRateLoop {
            start: Instant::now(),
            period,
            spin: spin.min(period),
            tick: None,
        }
    }

    pub fn period(&self) -> Duration {
        self.period
    }

    pub fn start(&self) -> Instant {
        self.start
    }

    /// Seconds from the loop's start to `at` (0 before it): the loop's clock.
    pub fn seconds_at(&self, at: Instant) -> f64 {
        at.saturating_duration_since(self.start).as_secs_f64()
    }

    /// Waits for the next deadline and returns it.
    pub fn wait(&mut self) -> Wake {
        let next = match self.tick {
            None => NextTick { index: 0, missed: 0 },
            Some(last) => next_tick(last, self.start.elapsed(), self.period),
        };
        let deadline = self.start + deadline_offset(self.period, next.index);
        let now = Instant::now();
        if let Some(until_spin) = deadline
            .checked_duration_since(now)
            .and_then(|d| d.checked_sub(self.spin))
        {
            std::thread::sleep(until_spin);
        }
        while Instant::now() < deadline {
            std::hint::spin_loop();
        }
        self.tick = Some(next.index);
        Wake {
            index: next.index,
            deadline,
            woke_at: Instant::now(),
            missed: next.missed,
        }
    }
}
