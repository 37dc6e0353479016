//! Time as every transport, loop, bridge and board reads it: nanoseconds
//! of one monotonic clock. On a host that clock is CLOCK_MONOTONIC, the
//! same in every process, so a deadline or a timestamp means the same
//! thing on both ends of a channel; on a board it is the board's own timer.
//!
//! Owns the one [`Clock`] trait (now, and waiting until a time), which is
//! `no_std` so the host's loops and the board's session (`link::board`)
//! read time through the same thing, and, with `std`, its real host
//! implementation, [`MonotonicClock`], with the deadline helpers around it.
//! Deadlines are plain `u64` nanoseconds of the clock, never
//! `std::time::Instant`, which is opaque: a fake clock in a test can move a
//! `u64`, not an `Instant`. The trait reads no hardware itself and nothing
//! here allocates.

#[cfg(feature = "std")]
mod monotonic;
#[cfg(feature = "std")]
pub use monotonic::{after, monotonic_ns, nanos, until, MonotonicClock};

/// A monotonic clock in nanoseconds, with waits until an absolute time.
///
/// A board's session only ever asks [`Clock::now_ns`]; a firmware's timer
/// can be a plain closure (`|| timer_ns()`: every `Fn() -> u64` is a clock).
/// The host's loops also wait with [`Clock::sleep_until`], which a clock
/// that can sleep (a kernel's, a fake one) overrides.
pub trait Clock {
    /// Now [ns].
    fn now_ns(&self) -> u64;
    /// Returns at `t_ns` or later; at once when `t_ns` has passed. A clock
    /// with no way to sleep waits as [`Clock::spin_until`] does.
    fn sleep_until(&self, t_ns: u64) {
        self.spin_until(t_ns);
    }
    /// Returns at `t_ns` or later by reading the clock in a loop, without
    /// sleeping: on time to the clock's resolution, at the price of a CPU
    /// kept busy until then.
    fn spin_until(&self, t_ns: u64) {
        while self.now_ns() < t_ns {
            core::hint::spin_loop();
        }
    }
}

impl<F: Fn() -> u64> Clock for F {
    #[inline]
    fn now_ns(&self) -> u64 {
        self()
    }
}

#[cfg(test)]
mod tests {
    use super::Clock;
    use core::cell::Cell;

    #[test]
    fn a_closure_is_a_clock_and_its_wait_returns_once_its_time_has_come() {
        let t = Cell::new(0u64);
        let clock = || {
            t.set(t.get() + 10);
            t.get()
        };
        assert_eq!(clock.now_ns(), 10);
        clock.sleep_until(95);
        assert!(t.get() >= 95, "waited to {}", t.get());
    }
}
