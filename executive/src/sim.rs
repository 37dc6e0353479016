//! The paper's scenario in one process, as fast as possible.
//!
//! Owns the closed loop of `octohil sim`: each cycle k measures the plant
//! (with seeded noise), forms the relative state against the desired pose at
//! `t_k = k / rate`, runs the control law, saturates, records, and integrates
//! `[t_k, t_k + T]` with that wrench held. It allocates nothing inside the
//! loop and reads no clock: what it produces depends on the scenario alone.
//! Whatever a caller wants per cycle (a trace, a log) it gets through the
//! observer, after the cycle's wrench is decided and before the plant steps.

use crate::config::Scenario;
use crate::cycle::{
    ControllerCore, CycleRecord, Divergence, Outcome, PlantCore, Recorder, RunResult,
};

/// Runs the scenario, calling `observe` once per recorded cycle.
pub fn run(scenario: &Scenario, mut observe: impl FnMut(&CycleRecord)) -> RunResult {
    let mut plant = PlantCore::new(scenario);
    let mut control = ControllerCore::new(scenario);
    let mut recorder = Recorder::new(scenario);
    let mut outcome = Outcome::Completed;

    for k in 0..scenario.cycles {
        let diverged = |why| Outcome::Diverged { cycle: k, why };
        let truth = plant.truth();
        // One desired pose a cycle, for the record and the controller alike.
        let desired = recorder.desired(k);
        let errors = match recorder.check_against(&truth, &desired) {
            Ok(e) => e,
            Err(why) => {
                outcome = diverged(why);
                break;
            }
        };
        let measured = plant.measure(k, &truth);
        let command = control.update_against(&measured, &desired);
        if !command.wrench.is_finite() {
            outcome = diverged(Divergence::NonFiniteWrench);
            break;
        }
        let mut record = recorder.record(k, &errors, &measured, &command);
        if let Some(wind) = plant.wind() {
            let health = crate::cycle::faults::rotor_health(&scenario.faults, k);
            record.environment = Some((wind, health.efficiency));
        }
        observe(&record);
        plant.advance(k, &command.wrench);
    }
    recorder.finish(outcome)
}
