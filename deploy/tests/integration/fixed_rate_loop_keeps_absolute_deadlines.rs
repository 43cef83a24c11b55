//! The fixed-rate loop on the real clock: each wake-up is at or after its deadline, deadlines sit on the
//! `start + k · period` grid, and an overrun skips the passed deadlines, counting them. Nothing here
//! asserts how late a wake-up is: that depends on the machine, and is for the benchmarks to report.

use std::time::Duration;

use hover_deploy::timing::{deadline_offset, FixedRateLoop};

#[test]
fn wake_ups_follow_the_deadline_grid_and_overruns_skip_deadlines() {
    let period = Duration::from_millis(2);
    let mut fixed = FixedRateLoop::new(period, Duration::from_micros(200));
    let mut last_index = None;
    let mut skipped = 0;
    for k in 0..12 {
        let wake = fixed.wait();
        assert!(wake.woke_at >= wake.deadline);
        assert_eq!(wake.deadline, fixed.start() + deadline_offset(period, wake.index));
        if let Some(last) = last_index {
            assert_eq!(wake.index, last + 1 + wake.missed, "tick {k}");
        } else {
            assert_eq!(wake.index, 0);
        }
        if k == 5 {
            // Overrun: three and a half periods of work.
            std::thread::sleep(Duration::from_micros(7_000));
        }
        if k == 6 {
            skipped = wake.missed;
        }
        last_index = Some(wake.index);
    }
    assert!(
        skipped >= 2,
        "a 7 ms tick in a 2 ms loop passes at least two deadlines, got {skipped}"
    );
}
