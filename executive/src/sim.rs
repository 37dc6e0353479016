//! The paper's scenario in one process, as fast as possible.
//!
//! Owns the closed loop of `octohil sim`: each cycle k measures the plant
//! (with seeded noise), forms the relative state against the desired pose at
//! `t_k = k / rate`, runs the control law, saturates, records, and integrates
//! `[t_k, t_k + T]` with that wrench held. It allocates nothing inside the
//! loop and reads no clock: what it produces depends on the scenario alone.
//! Whatever a caller wants per cycle (a trace, a log) it gets through the
//! observer, after the cycle's wrench is decided and before the plant steps.

use controller::Command;
use logs::Metrics;
use plant::nalgebra::Vector3;
use plant::rotors::RotorReport;
use plant::Measurement;

use crate::config::Scenario;
use crate::cycle::{ControllerCore, PlantCore, Pose, Recorder};

/// |r_BD| beyond which a run is declared diverged [m].
pub const DIVERGENCE_DISTANCE_M: f64 = 1000.0;

/// What the observer sees of one cycle.
#[derive(Clone, Copy, Debug)]
pub struct CycleRecord {
    /// Cycle number, from 0.
    pub k: u64,
    /// `t_k = k / rate` [s].
    pub t: f64,
    /// True relative position r^B_BD at t_k, body frame [m].
    pub position_error: Vector3<f64>,
    /// True relative MRP p_BD at t_k, |p| <= 1.
    pub attitude_error: Vector3<f64>,
    /// The vehicle's true pose at t_k.
    pub vehicle: Pose,
    /// The desired pose at t_k.
    pub desired: Pose,
    /// What the controller measured.
    pub measured: Measurement,
    /// The controller's output; `command.wrench` is applied over `[t_k, t_k+T]`.
    pub command: Command,
    /// What the rotors would do to make the applied wrench.
    pub rotors: RotorReport,
}

/// Why a run stopped early.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Divergence {
    /// The plant state has a NaN or an infinity.
    NonFiniteState,
    /// |r_BD| exceeded [`DIVERGENCE_DISTANCE_M`]; the distance [m].
    TooFar(f64),
    /// The controller produced a NaN or an infinity.
    NonFiniteWrench,
}

impl Divergence {
    /// A short reason for reports.
    #[must_use]
    pub fn reason(&self) -> String {
        match self {
            Self::NonFiniteState => "non-finite plant state".to_string(),
            Self::TooFar(d) => format!("|r_BD| = {d:.6e} m exceeds {DIVERGENCE_DISTANCE_M} m"),
            Self::NonFiniteWrench => "non-finite control wrench".to_string(),
        }
    }
}

/// How a run ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Outcome {
    /// Every planned cycle ran.
    Completed,
    /// Stopped at `cycle` for `why`; cycles before it were recorded.
    Diverged {
        /// The first cycle that could not run.
        cycle: u64,
        /// Why.
        why: Divergence,
    },
    /// Stopped on request or by supervision before the last cycle (the
    /// multi-process run only); cycles before `cycle` were recorded.
    Stopped {
        /// The first cycle that did not run.
        cycle: u64,
    },
}

/// Rotor figures over a run.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct RotorSummary {
    /// Cycles whose wrench the rotors could not make (negative thrust or over
    /// the speed limit).
    pub infeasible_cycles: u64,
    /// Highest rotor speed asked for [rad/s].
    pub max_rotor_speed_radps: f64,
}

/// The result of a run.
#[derive(Clone, Copy, Debug)]
pub struct RunResult {
    /// How it ended.
    pub outcome: Outcome,
    /// Cycles recorded.
    pub cycles_run: u64,
    /// Tracking metrics over the recorded cycles.
    pub metrics: Metrics,
    /// Rotor figures.
    pub rotors: RotorSummary,
}

/// Runs the scenario, calling `observe` once per recorded cycle.
pub fn run(scenario: &Scenario, mut observe: impl FnMut(&CycleRecord)) -> RunResult {
    let mut plant = PlantCore::new(scenario);
    let mut control = ControllerCore::new(scenario);
    let mut recorder = Recorder::new(scenario);
    let mut outcome = Outcome::Completed;

    for k in 0..scenario.cycles {
        let diverged = |why| Outcome::Diverged { cycle: k, why };
        let truth = plant.truth();
        let errors = match recorder.check(k, &truth) {
            Ok(e) => e,
            Err(why) => {
                outcome = diverged(why);
                break;
            }
        };
        let measured = plant.measure(&truth);
        let command = control.update(k, &measured);
        if !command.wrench.is_finite() {
            outcome = diverged(Divergence::NonFiniteWrench);
            break;
        }
        observe(&recorder.record(k, &errors, &measured, &command));
        plant.advance(k, &command.wrench);
    }
    recorder.finish(outcome)
}
