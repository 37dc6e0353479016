//! What `octohil board --live` shows: each run the board serves, as the
//! board sees it, on the log's topics and schemas, so the Foxglove layout
//! in `logs/foxglove/` works on a board too.
//!
//! Owns the mapping of the board's cycles onto the log's records: a
//! controller board's record of cycle k is the state it was sent and the
//! wrench it answered, with the errors taken against that (measured)
//! state, since the board never sees the truth; a plant board's is the
//! true state it answered for k and the wrench it integrated to reach it.
//! Each run is a log stream with no file ([`logs::LogSink::stream`]) whose
//! writer thread feeds the live view: the board's answer never waits on it.
//! It must not decide anything of the session (that is the session's).

use controller::Command;
use io::link::message::Hello;
use io::link::Role;
use logs::{CycleStatus, CycleTiming, LogOptions, LogSink};
use plant::{DualVector, Measurement};

use crate::config::Scenario;
use crate::cycle::Recorder;
use crate::live::{Live, Thinning};
use crate::logging::{cycle_log, run_info, LogDetail, TimeBase};
use crate::rt::host::unix_now_ns;

/// One run's stream.
struct RunView {
    sink: LogSink,
    recorder: Recorder,
    time: TimeBase,
    detail: LogDetail,
}

/// The live view of the runs a board serves.
pub struct BoardView<'a> {
    live: &'a Live,
    thinning: Thinning,
    run: Option<RunView>,
}

impl<'a> BoardView<'a> {
    /// A view on `live`, its per-cycle topics thinned by `thinning`.
    #[must_use]
    pub fn new(live: &'a Live, thinning: Thinning) -> Self {
        Self {
            live,
            thinning,
            run: None,
        }
    }

    /// A run starts: its stream opens (and the last one's ends).
    pub fn start_run(&mut self, scenario: &Scenario, role: Role, hello: &Hello) {
        self.end_run();
        let mut info = run_info(scenario, "board");
        info.planned_cycles = u64::from(hello.planned_cycles);
        match LogSink::stream(&info, &LogOptions::default(), self.live.tap(self.thinning)) {
            Ok(sink) => {
                self.run = Some(RunView {
                    sink,
                    recorder: Recorder::new(scenario),
                    time: TimeBase {
                        start_unix_ns: unix_now_ns(),
                        period_ns: scenario.period_ns(),
                    },
                    detail: LogDetail {
                        measured: true,
                        surface: role == Role::Controller,
                    },
                });
            }
            Err(e) => eprintln!("octohil board: live view: {e}"),
        }
    }

    /// A controller board's cycle `k`: the state it was sent, its command.
    pub fn controller_cycle(
        &mut self,
        k: u64,
        measured: &Measurement,
        command: &Command,
        fallback: bool,
    ) {
        self.record(k, measured, measured, command, fallback);
    }

    /// A plant board's cycle `k`: the state it answered (true and
    /// measured) and the wrench it integrated to reach it.
    pub fn plant_cycle(
        &mut self,
        k: u64,
        (truth, measured): (&Measurement, &Measurement),
        wrench: &DualVector,
        fallback: bool,
    ) {
        let command = Command {
            wrench: *wrench,
            unsaturated: *wrench,
            surface: DualVector::zero(),
        };
        self.record(k, truth, measured, &command, fallback);
    }

    fn record(
        &mut self,
        k: u64,
        pose: &Measurement,
        measured: &Measurement,
        command: &Command,
        fallback: bool,
    ) {
        let Some(run) = self.run.as_mut() else {
            return;
        };
        // A state beyond the run's bounds is the host's to stop on; the
        // view shows what it can.
        let Ok(errors) = run.recorder.check(k, pose) else {
            return;
        };
        let record = run.recorder.record(k, &errors, measured, command);
        let status = CycleStatus {
            fallback,
            ..CycleStatus::default()
        };
        let log = cycle_log(
            &record,
            (&run.time, run.detail),
            unix_now_ns(),
            &CycleTiming::default(),
            &status,
        );
        // The writer keeps up or drops and counts; the board never waits.
        let _ = run.sink.push(&log);
    }

    /// The run is over: its stream ends.
    pub fn end_run(&mut self) {
        if let Some(run) = self.run.take() {
            if let Err(e) = run.sink.finish(Vec::new()) {
                eprintln!("octohil board: live view: {e}");
            }
        }
    }
}

impl Drop for BoardView<'_> {
    fn drop(&mut self) {
        self.end_run();
    }
}
