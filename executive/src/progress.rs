//! The status line of a run, a board or a replay on a terminal: what it
//! has done so far, redrawn a few times a second on stderr.
//!
//! Owns the counters the observer bumps once a cycle ([`Progress::record`]:
//! relaxed atomic adds on the cycle thread, nothing that waits or
//! allocates) and the thread that reads them and draws ([`StatusLine`]).
//! That thread is started before the run takes real-time priority, so it
//! runs unpinned at normal priority, and it draws nothing when stderr is
//! not a terminal: scripts and `--json` see no difference.

use std::io::IsTerminal as _;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use logs::CycleStatus;

/// How often the line is redrawn.
const REDRAW: Duration = Duration::from_millis(250);

/// A run's counts so far.
#[derive(Debug, Default)]
pub struct Progress {
    cycles: AtomicU64,
    late: AtomicU64,
    fallbacks: AtomicU64,
    rejected: AtomicU64,
    runs: AtomicU64,
}

/// A copy of [`Progress`] at one moment.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Counts {
    /// Cycles recorded.
    pub cycles: u64,
    /// Cycles released late by the host or answered late by the controller.
    pub late: u64,
    /// Cycles whose applied command was the fallback.
    pub fallbacks: u64,
    /// Frames or answers a board link threw away.
    pub rejected: u64,
    /// Runs a board served.
    pub runs: u64,
}

impl Progress {
    /// Counts cycles with nothing to say of them (a board's answers, a
    /// replay's cycles).
    pub fn add_cycles(&self, n: u64) {
        self.cycles.fetch_add(n, Ordering::Relaxed);
    }

    /// Sets the count of frames a link threw away to its running total.
    pub fn set_rejected(&self, total: u64) {
        self.rejected.store(total, Ordering::Relaxed);
    }

    /// Sets the count of runs a board served.
    pub fn set_runs(&self, runs: u64) {
        self.runs.store(runs, Ordering::Relaxed);
    }

    /// Counts one recorded cycle.
    pub fn record(&self, status: &CycleStatus) {
        self.cycles.fetch_add(1, Ordering::Relaxed);
        if status.host_late || status.controller_late {
            self.late.fetch_add(1, Ordering::Relaxed);
        }
        if status.fallback {
            self.fallbacks.fetch_add(1, Ordering::Relaxed);
        }
        if status.link_rejected > 0 {
            self.rejected
                .fetch_add(u64::from(status.link_rejected), Ordering::Relaxed);
        }
    }

    /// The counts now.
    #[must_use]
    pub fn counts(&self) -> Counts {
        Counts {
            cycles: self.cycles.load(Ordering::Relaxed),
            late: self.late.load(Ordering::Relaxed),
            fallbacks: self.fallbacks.load(Ordering::Relaxed),
            rejected: self.rejected.load(Ordering::Relaxed),
            runs: self.runs.load(Ordering::Relaxed),
        }
    }
}

/// What the line says of the run besides its counts.
#[derive(Clone, Debug)]
pub struct RunShape {
    /// Cycles planned.
    pub planned: u64,
    /// The rate [Hz].
    pub rate_hz: f64,
    /// The board link, when one side is a board.
    pub link: Option<String>,
}

/// The status line for `counts` after `elapsed_s` of wall time, with the
/// log at `log_bytes`.
#[must_use]
pub fn line(shape: &RunShape, counts: &Counts, elapsed_s: f64, log_bytes: Option<u64>) -> String {
    let planned_s = shape.planned as f64 / shape.rate_hz;
    let done_s = counts.cycles as f64 / shape.rate_hz;
    let mut s = format!(
        "{elapsed_s:.1} s | simulated {done_s:.1} of {planned_s:.1} s | cycle {} of {} | late {} | fallbacks {}",
        counts.cycles, shape.planned, counts.late, counts.fallbacks
    );
    if let Some(link) = &shape.link {
        s.push_str(&format!(" | {link}: {} rejected", counts.rejected));
    }
    if let Some(b) = log_bytes {
        s.push_str(&format!(" | log {:.1} MB", b as f64 / 1e6));
    }
    s
}

/// A board's status line: the side it plays on which link, the runs it
/// served, its answers and the frames its link threw away.
#[must_use]
pub fn board_line(role: &str, link: &str, counts: &Counts, elapsed_s: f64) -> String {
    format!(
        "{elapsed_s:.1} s | board {role} on {link} | runs {} | answered {} | rejected {}",
        counts.runs, counts.cycles, counts.rejected
    )
}

/// A replay's status line: cycles flown again of those the log holds.
#[must_use]
pub fn replay_line(total: u64, counts: &Counts, elapsed_s: f64) -> String {
    format!(
        "{elapsed_s:.1} s | replayed {} of {total} cycles",
        counts.cycles
    )
}

/// What a status line says, given the counts and the wall time so far.
pub type Render = Box<dyn Fn(&Counts, f64) -> String + Send>;

/// A run's line ([`line`]) with the log's size read from `log`.
#[must_use]
pub fn run_render(shape: RunShape, log: Option<PathBuf>) -> Render {
    Box::new(move |counts, elapsed| {
        let bytes = log
            .as_deref()
            .and_then(|p| std::fs::metadata(p).ok())
            .map(|m| m.len());
        line(&shape, counts, elapsed, bytes)
    })
}

/// The status line's thread, when stderr is a terminal.
pub struct StatusLine {
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl StatusLine {
    /// Starts redrawing `render` of `progress` on stderr; `None` when
    /// stderr is not a terminal or `quiet` asks for nothing.
    #[must_use]
    pub fn start(progress: Arc<Progress>, render: Render, quiet: bool) -> Option<Self> {
        if quiet || !std::io::stderr().is_terminal() {
            return None;
        }
        let stop = Arc::new(AtomicBool::new(false));
        let thread = {
            let stop = Arc::clone(&stop);
            std::thread::Builder::new()
                .name("status-line".to_string())
                .spawn(move || draw(&progress, &render, &stop))
                .ok()?
        };
        Some(Self {
            stop,
            thread: Some(thread),
        })
    }

    /// Clears the line and stops its thread.
    pub fn finish(mut self) {
        self.stop_now();
    }

    fn stop_now(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

impl Drop for StatusLine {
    fn drop(&mut self) {
        self.stop_now();
    }
}

/// The drawing loop, until told to stop.
fn draw(progress: &Progress, render: &Render, stop: &AtomicBool) {
    let bar = indicatif::ProgressBar::with_draw_target(
        None,
        indicatif::ProgressDrawTarget::stderr_with_hz(8),
    );
    if let Ok(style) = indicatif::ProgressStyle::with_template("{msg}") {
        bar.set_style(style);
    }
    let start = Instant::now();
    // Drawn once at least: a job done before this thread first ran (a
    // short replay on a fast host) still shows its line.
    loop {
        bar.set_message(render(&progress.counts(), start.elapsed().as_secs_f64()));
        bar.tick();
        if stop.load(Ordering::Relaxed) {
            break;
        }
        std::thread::sleep(REDRAW);
    }
    bar.finish_and_clear();
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_follow_the_statuses() {
        let p = Progress::default();
        p.record(&CycleStatus::default());
        p.record(&CycleStatus {
            controller_late: true,
            fallback: true,
            link_rejected: 3,
            ..CycleStatus::default()
        });
        p.record(&CycleStatus {
            host_late: true,
            ..CycleStatus::default()
        });
        assert_eq!(
            p.counts(),
            Counts {
                cycles: 3,
                late: 2,
                fallbacks: 1,
                rejected: 3,
                runs: 0,
            }
        );
    }

    #[test]
    fn the_line_says_time_cycles_misses_link_and_log() {
        let shape = RunShape {
            planned: 20_000,
            rate_hz: 1000.0,
            link: Some("serial:/dev/ttyACM0".to_string()),
        };
        let c = Counts {
            cycles: 3200,
            late: 2,
            fallbacks: 1,
            rejected: 4,
            runs: 0,
        };
        assert_eq!(
            line(&shape, &c, 3.24, Some(2_100_000)),
            "3.2 s | simulated 3.2 of 20.0 s | cycle 3200 of 20000 | late 2 | fallbacks 1 | serial:/dev/ttyACM0: 4 rejected | log 2.1 MB"
        );
        let shape = RunShape {
            link: None,
            ..shape
        };
        assert!(!line(&shape, &c, 3.24, None).contains("rejected"));
    }

    #[test]
    fn a_board_s_and_a_replay_s_lines() {
        let p = Progress::default();
        p.add_cycles(1200);
        p.set_rejected(3);
        p.set_rejected(5);
        p.set_runs(2);
        assert_eq!(
            board_line("controller", "/dev/pts/4", &p.counts(), 12.04),
            "12.0 s | board controller on /dev/pts/4 | runs 2 | answered 1200 | rejected 5"
        );
        assert_eq!(
            replay_line(20_000, &p.counts(), 0.5),
            "0.5 s | replayed 1200 of 20000 cycles"
        );
    }
}
