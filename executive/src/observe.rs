//! Where a run's cycles go while it runs: the MCAP log and the CSV trace,
//! without the cycle thread ever waiting on a file in real time.
//!
//! Trace rows leave the cycle thread through a preallocated lock-free
//! queue; a writer thread does the I/O. In real time a full queue drops the
//! row (counted as `trace_dropped`); with `--afap` the loop waits for room,
//! so nothing is lost. The log has its own queue and thread
//! (`logs::LogSink`).

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use crossbeam::queue::ArrayQueue;
use logs::{CycleStatus, CycleTiming, LogSink};

use crate::cycle::events::Event;
use crate::cycle::CycleRecord;
use crate::logging::{self, LogDetail, TimeBase};
use crate::progress::Progress;
use crate::report::TraceWriter;
use crate::rt::host::unix_now_ns;
use crate::rt::RealtimeJson;
use crate::run::cycle_loop::Observer;

/// Trace rows the queue holds before real time drops one.
const TRACE_QUEUE: usize = 16_384;

/// What `octohil run` does with each cycle: the log, and the trace queue.
pub struct RunObserver<'a> {
    log: &'a LogSink,
    trace: Option<&'a ArrayQueue<CycleRecord>>,
    afap: bool,
    /// The status line's counts, when there is one.
    progress: Option<&'a Progress>,
    /// The log's time base, set when the loop starts.
    pub time: TimeBase,
    /// What the cycle records keep.
    detail: LogDetail,
}

impl Observer for RunObserver<'_> {
    fn started(&mut self, start_unix_ns: u64, realtime: &RealtimeJson) {
        self.time.start_unix_ns = start_unix_ns;
        self.log.begin(start_unix_ns);
        self.log
            .add_metadata("realtime", logging::realtime_metadata(realtime));
    }

    fn cycle(&mut self, record: &CycleRecord, timing: &CycleTiming, status: &CycleStatus) -> bool {
        if let Some(p) = self.progress {
            p.record(status);
        }
        // Against no clock (`--afap`), a cycle is recorded whenever the
        // loop gets to it, ahead of its scheduled release: its publish time
        // is that release, as `sim`'s is, so the log stays in the run's span.
        let recorded = if self.afap {
            self.time.release(record.k)
        } else {
            unix_now_ns()
        };
        let entry = logging::cycle_log(record, (&self.time, self.detail), recorded, timing, status);
        if self.afap {
            self.log.push_waiting(&entry);
        } else {
            self.log.push(&entry);
        }
        let Some(queue) = self.trace else {
            return true;
        };
        let mut r = *record;
        loop {
            match queue.push(r) {
                Ok(()) => return true,
                Err(back) if self.afap => {
                    r = back;
                    std::thread::yield_now();
                }
                Err(_) => return false,
            }
        }
    }

    fn event(&mut self, e: &Event, start_unix_ns: u64) {
        self.log.push_event(&logs::EventLog {
            cycle: e.cycle,
            log_time_ns: start_unix_ns + e.cycle * self.time.period_ns,
            level: e.kind.level(),
            kind: e.kind.as_str(),
            detail: e.detail,
        });
    }
}

/// Runs `body` with an observer that logs to `log` and, when `trace` is
/// given, writes the trace on a thread of its own; returns what `body`
/// returned and the log's time base once every row is written.
pub fn observed<R>(
    log: &LogSink,
    trace: Option<&mut TraceWriter>,
    (afap, progress): (bool, Option<&Progress>),
    (period_ns, detail): (u64, LogDetail),
    body: impl FnOnce(&mut RunObserver<'_>) -> R,
) -> (R, TimeBase) {
    let queue = ArrayQueue::new(TRACE_QUEUE);
    let done = AtomicBool::new(false);
    std::thread::scope(|scope| {
        let writer = trace.map(|t| {
            let (queue, done) = (&queue, &done);
            scope.spawn(move || loop {
                match queue.pop() {
                    Some(r) => t.write(&r),
                    None if done.load(Ordering::Acquire) && queue.is_empty() => break,
                    None => std::thread::sleep(Duration::from_millis(1)),
                }
            })
        });
        let mut observer = RunObserver {
            log,
            trace: writer.is_some().then_some(&queue),
            afap,
            progress,
            time: TimeBase {
                start_unix_ns: 0,
                period_ns,
            },
            detail,
        };
        let result = body(&mut observer);
        done.store(true, Ordering::Release);
        if let Some(w) = writer {
            let _ = w.join();
        }
        (result, observer.time)
    })
}
