//! The host's clock: CLOCK_MONOTONIC through the kernel, and the deadline
//! arithmetic the std transports share. Owns [`MonotonicClock`] and the
//! helpers around it; the trait is the parent module's, so a board without
//! std reads time through the same one. Nothing here allocates.

use std::time::Duration;

use nix::sys::time::TimeSpec;
use nix::time::{clock_gettime, clock_nanosleep, ClockId, ClockNanosleepFlags};

use super::Clock;

/// CLOCK_MONOTONIC, with `clock_nanosleep(TIMER_ABSTIME)` sleeps: a late
/// wake-up never shifts the schedule that follows.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MonotonicClock;

impl Clock for MonotonicClock {
    #[inline]
    fn now_ns(&self) -> u64 {
        monotonic_ns()
    }

    fn sleep_until(&self, t_ns: u64) {
        let ts = TimeSpec::new((t_ns / 1_000_000_000) as i64, (t_ns % 1_000_000_000) as i64);
        while let Err(nix::errno::Errno::EINTR) = clock_nanosleep(
            ClockId::CLOCK_MONOTONIC,
            ClockNanosleepFlags::TIMER_ABSTIME,
            &ts,
        ) {}
    }
}

/// CLOCK_MONOTONIC now [ns].
#[must_use]
#[inline]
pub fn monotonic_ns() -> u64 {
    match clock_gettime(ClockId::CLOCK_MONOTONIC) {
        Ok(ts) => (ts.tv_sec() as u64) * 1_000_000_000 + ts.tv_nsec() as u64,
        // CLOCK_MONOTONIC cannot fail on Linux; 0 keeps the types simple.
        Err(_) => 0,
    }
}

/// `d` in nanoseconds, saturating at `u64::MAX` (584 years).
#[must_use]
#[inline]
pub fn nanos(d: Duration) -> u64 {
    u64::try_from(d.as_nanos()).unwrap_or(u64::MAX)
}

/// The CLOCK_MONOTONIC deadline `d` from now [ns].
#[must_use]
#[inline]
pub fn after(d: Duration) -> u64 {
    monotonic_ns().saturating_add(nanos(d))
}

/// What is left of the CLOCK_MONOTONIC deadline `deadline_ns`, zero once
/// it has passed.
#[must_use]
#[inline]
pub fn until(deadline_ns: u64) -> Duration {
    Duration::from_nanos(deadline_ns.saturating_sub(monotonic_ns()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_absolute_sleep_never_returns_early_and_a_past_one_returns_at_once() {
        let clock = MonotonicClock;
        let target = clock.now_ns() + 2_000_000;
        clock.sleep_until(target);
        assert!(clock.now_ns() >= target);
        let before = clock.now_ns();
        clock.sleep_until(before - 1_000_000);
        // Returned at once: far less than the millisecond it was in the past.
        assert!(clock.now_ns() - before < 1_000_000_000);
    }

    #[test]
    fn a_spin_returns_at_its_time_and_not_before() {
        let clock = MonotonicClock;
        let target = clock.now_ns() + 200_000;
        clock.spin_until(target);
        assert!(clock.now_ns() >= target);
    }

    #[test]
    fn deadlines_count_down_to_zero() {
        let d = after(Duration::from_millis(50));
        let left = until(d);
        assert!(left <= Duration::from_millis(50) && left > Duration::from_millis(40));
        assert_eq!(until(monotonic_ns() - 1), Duration::ZERO);
        assert_eq!(after(Duration::MAX), u64::MAX);
    }
}
