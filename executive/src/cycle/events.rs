//! What the executive records of a run besides its cycles: the event list,
//! without allocating (fixed capacity; events past it are counted, not
//! stored). The per-cycle timings, histograms and miss counts are
//! `logs::timing`'s, shared with the log reader, and re-exported here.

pub use logs::timing::{
    CycleStatus, CycleTiming, Latency, LatencySummary, Misses, TimingSummary, Timings,
};
use logs::Level;
use serde::Serialize;

/// What happened.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EventKind {
    /// Every role is ready; t0 is set.
    Started,
    /// A real-time request was refused (detail in the realtime report).
    PrivilegeMissing,
    /// The controller process exited or was killed.
    ControllerExited,
    /// A new controller process is ready.
    ControllerRespawned,
    /// The plant process exited.
    PlantExited,
    /// The plant did not answer within the supervision timeout.
    PlantUnresponsive,
    /// The fallback wrench replaced the controller's.
    FallbackApplied,
    /// The controller's wrench was refused (non-finite or out of limits).
    WrenchRejected,
    /// The controller's wrench came back after misses.
    ControlResumed,
    /// The run stopped.
    Stopped,
    /// A scheduled fault began to act (the detail says which).
    FaultStarted,
    /// A scheduled fault stopped acting.
    FaultEnded,
}

impl EventKind {
    /// The name used in the JSON.
    #[must_use]
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Started => "started",
            Self::PrivilegeMissing => "privilege_missing",
            Self::ControllerExited => "controller_exited",
            Self::ControllerRespawned => "controller_respawned",
            Self::PlantExited => "plant_exited",
            Self::PlantUnresponsive => "plant_unresponsive",
            Self::FallbackApplied => "fallback_applied",
            Self::WrenchRejected => "wrench_rejected",
            Self::ControlResumed => "control_resumed",
            Self::Stopped => "stopped",
            Self::FaultStarted => "fault_started",
            Self::FaultEnded => "fault_ended",
        }
    }

    /// How serious it is, for the log.
    #[must_use]
    pub fn level(self) -> Level {
        match self {
            Self::Started | Self::ControllerRespawned | Self::ControlResumed | Self::FaultEnded => {
                Level::Info
            }
            Self::FaultStarted => Level::Warning,
            Self::PrivilegeMissing
            | Self::FallbackApplied
            | Self::WrenchRejected
            | Self::Stopped => Level::Warning,
            Self::ControllerExited | Self::PlantExited | Self::PlantUnresponsive => Level::Error,
        }
    }
}

/// One event, with a static detail so recording it never allocates.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Event {
    /// The cycle it was noticed in.
    pub cycle: u64,
    /// What.
    pub kind: EventKind,
    /// A short explanation.
    pub detail: &'static str,
}

/// An event as printed.
#[derive(Clone, Debug, Serialize)]
pub struct EventJson {
    /// The cycle.
    pub cycle: u64,
    /// The kind.
    pub kind: &'static str,
    /// The explanation.
    pub detail: String,
}

/// A bounded event list.
pub struct Events {
    list: Vec<Event>,
    dropped: u64,
}

impl Events {
    /// Room for `capacity` events, allocated now.
    #[must_use]
    pub fn with_capacity(capacity: usize) -> Self {
        Self {
            list: Vec::with_capacity(capacity),
            dropped: 0,
        }
    }

    /// Records an event, or counts it when the list is full.
    #[inline]
    pub fn push(&mut self, cycle: u64, kind: EventKind, detail: &'static str) {
        if self.list.len() < self.list.capacity() {
            self.list.push(Event {
                cycle,
                kind,
                detail,
            });
        } else {
            self.dropped += 1;
        }
    }

    /// Events recorded.
    #[must_use]
    pub fn list(&self) -> &[Event] {
        &self.list
    }

    /// Events that did not fit.
    #[must_use]
    pub fn dropped(&self) -> u64 {
        self.dropped
    }

    /// True when an event of `kind` was recorded.
    #[must_use]
    pub fn contains(&self, kind: EventKind) -> bool {
        self.list.iter().any(|e| e.kind == kind)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_full_event_list_counts_instead_of_growing() {
        let mut e = Events::with_capacity(2);
        for k in 0..5 {
            e.push(k, EventKind::FallbackApplied, "test");
        }
        assert_eq!(e.list().len(), 2);
        assert_eq!(e.dropped(), 3);
        assert!(e.contains(EventKind::FallbackApplied));
    }
}
