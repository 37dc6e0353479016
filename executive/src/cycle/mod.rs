//! The pure pieces of one cycle, shared by every way of running it (`sim`
//! in one process, `run` over shared memory, the board emulator, the
//! tests): nothing here reads a clock, does I/O or allocates per cycle.
//!
//! - [`cores`]: the plant, the controller and the executive's record, each
//!   a thin core over the pure crates, so every runner does the same
//!   arithmetic in the same order;
//! - [`actuation`]: a command at either level (wrench or motors) and the
//!   actuator stage that makes a wrench of it;
//! - [`arbiter`]: the decision of each cycle (which command is applied and
//!   why), generic over the command;
//! - [`outcome`]: what a cycle and a run come to (`CycleRecord`,
//!   `Outcome`, `RunResult`);
//! - [`events`]: the bounded event list of a run;
//! - [`convert`]: the cores' types to and from the wire types;
//! - [`emulation`]: the seeded delay line of an emulated link.
//!
//! Must not: touch a process, a port, a file or the clock.

pub mod actuation;
pub mod arbiter;
pub mod convert;
pub mod cores;
pub mod emulation;
pub mod events;
pub mod faults;
pub mod outcome;

pub use actuation::{Actuation, ActuationRules, Actuator};
pub use arbiter::{Arbiter, ArbiterSettings, Arrival, CommandRules, Decision, WrenchRules};
pub use cores::{ControllerCore, PlantCore, Recorder};
pub use outcome::{
    CycleRecord, Divergence, Outcome, Pose, RotorSummary, RunResult, TrueErrors,
    DIVERGENCE_DISTANCE_M,
};
