//! A recorded run flown again without its peers (`octohil replay`): the
//! scenario rebuilt from the log's own configuration, the plant
//! re-integrated with the wrench the log says was applied in each cycle,
//! and its true state held to the logged one, to the last bit.
//!
//! Owns that re-integration and the comparison; it reads no file and no
//! clock (the command reads the log). The wrench recorded is what the
//! executive handed the plant, whoever computed it (the controller process,
//! a board over a link, the fallback), so a run with a controller board in
//! it replays with no board attached. A log whose plant was a board has no
//! model to re-integrate, and is refused.

use logs::{CycleLog, RunLog};
use plant::DualVector;
use serde::Serialize;

use crate::config::{Config, Scenario};
use crate::cycle::convert::command;
use crate::cycle::{CycleRecord, Outcome, PlantCore, Recorder, RunResult};

/// A log that cannot be replayed, and why.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    /// The log has no configuration to rebuild the scenario from.
    #[error(
        "the log has no `config` in its `octohil` metadata: not a log this version can replay"
    )]
    NoConfig,
    /// Its configuration does not give a scenario.
    #[error("the log's configuration: {0}")]
    Config(String),
    /// Its plant was a board: there is no model to re-integrate.
    #[error("the plant of this run was a board ({0}): there is no model to re-integrate")]
    PlantBoard(String),
}

/// Where the replayed state first left the logged one.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Difference {
    /// The first cycle whose true state differs.
    pub cycle: u64,
    /// The cycle whose applied wrench led to it (the one before), if any:
    /// a changed wrench at k shows in the state at k + 1.
    pub wrench_cycle: Option<u64>,
    /// The largest difference of a position component there [m].
    pub position_m: f64,
    /// The largest difference of an attitude quaternion component there.
    pub attitude: f64,
}

/// The `replay` object of `replay --json`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ReplaySummary {
    /// Cycles compared.
    pub cycles: u64,
    /// Every compared state equal to the logged one, bit for bit.
    pub identical: bool,
    /// The first difference, if any.
    pub first_difference: Option<Difference>,
}

/// The scenario a log was run with, from the configuration it carries.
pub fn scenario_of(log: &RunLog) -> Result<(Config, Scenario), ReplayError> {
    let text = log
        .metadata
        .get("octohil")
        .and_then(|m| m.get("config"))
        .ok_or(ReplayError::NoConfig)?;
    let config: Config =
        serde_json::from_str(text).map_err(|e| ReplayError::Config(e.to_string()))?;
    if let Some(link) = &config.executive.plant_link {
        return Err(ReplayError::PlantBoard(link.clone()));
    }
    let scenario = config
        .scenario("<the log's configuration>")
        .map_err(|e| ReplayError::Config(e.to_string()))?;
    Ok((config, scenario))
}

/// Re-integrates `cycles` (the log's, in order from 0) in `scenario`,
/// comparing each true state with the logged one; `observe` gets each
/// replayed cycle's record (errors from the replayed state, the logged
/// wrench), as `sim` gives its own.
pub fn replay(
    scenario: &Scenario,
    cycles: &[CycleLog],
    mut observe: impl FnMut(&CycleRecord),
) -> (RunResult, ReplaySummary) {
    let mut plant = PlantCore::new(scenario);
    let mut recorder = Recorder::new(scenario);
    let mut first: Option<Difference> = None;
    let mut compared = 0;
    let mut outcome = Outcome::Completed;
    for (k, logged) in (0u64..).zip(cycles) {
        if logged.cycle != k {
            // A gap in the log (records dropped): nothing to apply from here.
            outcome = Outcome::Stopped { cycle: k };
            break;
        }
        let truth = plant.truth();
        let (dp, dq) = difference(&truth, logged);
        if first.is_none() && (dp != 0.0 || dq != 0.0 || dp.is_nan() || dq.is_nan()) {
            first = Some(Difference {
                cycle: k,
                wrench_cycle: k.checked_sub(1),
                position_m: dp,
                attitude: dq,
            });
        }
        compared += 1;
        let errors = match recorder.check(k, &truth) {
            Ok(e) => e,
            Err(why) => {
                outcome = Outcome::Diverged { cycle: k, why };
                break;
            }
        };
        let applied = command(logged.wrench, logged.unsaturated, logged.surface);
        let measured = logs_measured(logged);
        observe(&recorder.record(k, &errors, &measured, &applied));
        plant.advance(k, &DualVector::from_array(logged.wrench));
    }
    if outcome == Outcome::Completed && compared < scenario.cycles {
        outcome = Outcome::Stopped { cycle: compared };
    }
    let summary = ReplaySummary {
        cycles: compared,
        identical: first.is_none(),
        first_difference: first,
    };
    (recorder.finish(outcome), summary)
}

/// The largest componentwise differences of position and attitude between
/// a replayed true state and the logged one (NaN when either is NaN).
fn difference(truth: &plant::Measurement, logged: &CycleLog) -> (f64, f64) {
    let q = &truth.attitude;
    let replayed_q = [q.w, q.i, q.j, q.k];
    let worst = |a: &[f64], b: &[f64]| {
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, |m: f64, d| if d.is_nan() || d > m { d } else { m })
    };
    let p: [f64; 3] = truth.position.into();
    (
        worst(&p, &logged.vehicle.position),
        worst(&replayed_q, &logged.vehicle.attitude),
    )
}

/// The measured state the log holds for a cycle.
fn logs_measured(c: &CycleLog) -> plant::Measurement {
    use plant::nalgebra::{Quaternion, Vector3};
    let [w, x, y, z] = c.attitude;
    plant::Measurement {
        position: Vector3::from(c.position),
        attitude: Quaternion::new(w, x, y, z),
        velocity: Vector3::from(c.velocity),
        angular_velocity: Vector3::from(c.angular_velocity),
    }
}
