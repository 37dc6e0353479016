//! Counting heap allocations on the cycle path.
//!
//! A global allocator that forwards to the system's and counts the
//! allocations made by threads that asked to be counted (the cycle threads of
//! the executive and the roles). Other threads (supervisors, the trace
//! writer) allocate freely and are not counted. The `octohil` binary installs
//! it; each process reports what its cycle thread allocated after warm-up.
//!
//! Every cycle path allocates nothing after warm-up, and a test holds that.
//! (This counter is how it was found that iceoryx2 0.10's publish-subscribe
//! allocates once per loaned sample, which is why the transport uses
//! blackboards; see `io::ipc`.)
#![allow(unsafe_code)] // GlobalAlloc is an unsafe trait; this only forwards to System.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicU64, Ordering};

static COUNT: AtomicU64 = AtomicU64::new(0);

thread_local! {
    static TRACKED: Cell<bool> = const { Cell::new(false) };
}

/// The counting allocator.
pub struct CountingAllocator;

#[inline]
fn note() {
    // try_with: during thread teardown the flag may be gone; not counted.
    if TRACKED.try_with(Cell::get).unwrap_or(false) {
        COUNT.fetch_add(1, Ordering::Relaxed);
    }
}

// SAFETY: every method forwards to `System` with the caller's arguments
// unchanged; counting touches only an atomic and a const thread-local.
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note();
        // SAFETY: forwarded as is; the caller upholds `alloc`'s contract.
        unsafe { System.alloc(layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        note();
        // SAFETY: as above.
        unsafe { System.alloc_zeroed(layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note();
        // SAFETY: as above.
        unsafe { System.realloc(ptr, layout, new_size) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: as above.
        unsafe { System.dealloc(ptr, layout) }
    }
}

/// Counts the calling thread's allocations from now on.
pub fn track_this_thread() {
    TRACKED.with(|t| t.set(true));
}

/// Allocations counted so far, over all tracked threads of the process.
#[must_use]
pub fn count() -> u64 {
    COUNT.load(Ordering::Relaxed)
}

/// Allocations of the tracked threads since a warm-up point.
#[derive(Clone, Copy, Debug, Default)]
pub struct SinceWarmup {
    baseline: Option<u64>,
}

impl SinceWarmup {
    /// Cycle from which allocations count: the first cycles may still touch
    /// lazily initialised state (first sends, first page faults).
    pub const WARMUP_CYCLES: u64 = 10;

    /// Marks the warm-up point when `cycle` reaches it.
    #[inline]
    pub fn at_cycle(&mut self, cycle: u64) {
        if self.baseline.is_none() && cycle >= Self::WARMUP_CYCLES {
            self.baseline = Some(count());
        }
    }

    /// Allocations since the warm-up point (0 before it).
    #[inline]
    #[must_use]
    pub fn allocations(&self) -> u64 {
        self.baseline.map_or(0, |b| count() - b)
    }
}
