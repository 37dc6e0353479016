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

use std::ops::ControlFlow;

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

/// The configuration a log was run with, as it carries it.
pub fn config_of(log: &RunLog) -> Result<Config, ReplayError> {
    let text = log
        .metadata
        .get("octohil")
        .and_then(|m| m.get("config"))
        .ok_or(ReplayError::NoConfig)?;
    serde_json::from_str(text).map_err(|e| ReplayError::Config(e.to_string()))
}

/// The scenario of `config`, with another law when `law` says so.
pub fn scenario_with(
    config: &Config,
    law: Option<crate::config::LawName>,
) -> Result<Scenario, ReplayError> {
    let mut c = config.clone();
    if let Some(l) = law {
        c.controller.law = l;
    }
    c.scenario("<the log's configuration>")
        .map_err(|e| ReplayError::Config(e.to_string()))
}

/// The scenario a log was run with, for flying its plant again: refused
/// when the plant was a board.
pub fn scenario_of(log: &RunLog) -> Result<(Config, Scenario), ReplayError> {
    let config = config_of(log)?;
    if let Some(link) = &config.executive.plant_link {
        return Err(ReplayError::PlantBoard(link.to_string()));
    }
    let scenario = scenario_with(&config, None)?;
    Ok((config, scenario))
}

/// The `open_loop` object of `replay --open-loop --json`: a controller fed
/// the recorded measured states, its wrench against the recorded one.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct OpenLoopSummary {
    /// Cycles fed.
    pub cycles: u64,
    /// Of those, compared: the recorded wrench was the controller's, not
    /// the executive's fallback.
    pub compared: u64,
    /// Every compared wrench equal to the recorded one, bit for bit.
    pub identical: bool,
    /// The first compared cycle whose wrench differs.
    pub first_difference: Option<u64>,
    /// Compared cycles whose wrench differs.
    pub differing: u64,
    /// The largest force difference of a component [N].
    pub max_force_n: f64,
    /// The largest torque difference of a component [N·m].
    pub max_torque_nm: f64,
    /// The mean over the compared cycles of the largest force difference [N].
    pub mean_force_n: f64,
    /// The mean of the largest torque difference [N·m].
    pub mean_torque_nm: f64,
}

/// The measured states of `cycles` (in order from 0): the logged ones when
/// the log has them (a plant board's), otherwise drawn again: the plant
/// re-integrated under the logged wrenches in the log's scenario, with the
/// run's seeded noise, as the run's plant process drew them. Stops at a
/// gap in the log.
#[must_use]
pub fn measured_states(scenario: &Scenario, cycles: &[CycleLog]) -> Vec<plant::Measurement> {
    if cycles.iter().all(|c| c.measured.is_some()) {
        return cycles.iter().filter_map(logs_measured).collect();
    }
    let mut out = Vec::with_capacity(cycles.len());
    fly_again(scenario, cycles, |_, flown| {
        out.push(flown.measured);
        ControlFlow::Continue(())
    });
    out
}

/// One cycle of a log flown again.
struct Flown {
    /// The true state the plant reached at the cycle.
    truth: plant::Measurement,
    /// The measured state of the cycle: the logged one, or the one the
    /// run's plant drew from `truth`.
    measured: plant::Measurement,
}

/// How flying a log again ended.
enum Landed {
    /// Every cycle of the log was flown.
    AtTheEnd,
    /// The log has a gap here (records dropped): nothing to apply from it.
    AtAGap(u64),
    /// The caller stopped it.
    Stopped,
}

/// Flies the plant of `scenario` again under the logged wrenches of
/// `cycles`, in order from 0: `each` gets each cycle's record and what was
/// flown, then the cycle's logged wrench is applied. The noise is drawn once
/// a cycle, logged state or not, as the run's plant process draws it.
fn fly_again(
    scenario: &Scenario,
    cycles: &[CycleLog],
    mut each: impl FnMut(&CycleLog, &Flown) -> ControlFlow<()>,
) -> Landed {
    let mut plant = PlantCore::new(scenario);
    for (k, logged) in (0u64..).zip(cycles) {
        if logged.cycle != k {
            return Landed::AtAGap(k);
        }
        let truth = plant.truth();
        let drawn = plant.measure(k, &truth);
        let measured = logs_measured(logged).unwrap_or(drawn);
        if each(logged, &Flown { truth, measured }).is_break() {
            return Landed::Stopped;
        }
        plant.advance(k, &DualVector::from_array(logged.wrench));
    }
    Landed::AtTheEnd
}

/// Feeds the measured states of `cycles` (in order, see [`measured_states`])
/// to the controller of `scenario`, against the desired pose of each cycle,
/// and compares its (saturated) wrench with the recorded one.
#[must_use]
pub fn open_loop(scenario: &Scenario, cycles: &[CycleLog]) -> OpenLoopSummary {
    let measured = measured_states(scenario, cycles);
    let mut control = crate::cycle::ControllerCore::new(scenario);
    let mut s = OpenLoopSummary {
        identical: true,
        ..OpenLoopSummary::default()
    };
    let (mut sum_f, mut sum_t) = (0.0, 0.0);
    for (c, m) in cycles.iter().zip(&measured) {
        s.cycles += 1;
        let w = control.update(c.cycle, m).wrench.to_array();
        if c.fallback {
            continue;
        }
        s.compared += 1;
        let d: [f64; 6] = core::array::from_fn(|i| (w[i] - c.wrench[i]).abs());
        let df = d[..3].iter().fold(0.0f64, |m, x| m.max(*x));
        let dt = d[3..].iter().fold(0.0f64, |m, x| m.max(*x));
        if w != c.wrench {
            s.identical = false;
            s.differing += 1;
            s.first_difference.get_or_insert(c.cycle);
        }
        s.max_force_n = s.max_force_n.max(df);
        s.max_torque_nm = s.max_torque_nm.max(dt);
        sum_f += df;
        sum_t += dt;
    }
    if s.compared > 0 {
        s.mean_force_n = sum_f / s.compared as f64;
        s.mean_torque_nm = sum_t / s.compared as f64;
    }
    s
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
    let mut control = crate::cycle::ControllerCore::new(scenario);
    let mut recorder = Recorder::new(scenario);
    let mut first: Option<Difference> = None;
    let mut compared = 0;
    let mut outcome = Outcome::Completed;
    let landed = fly_again(scenario, cycles, |logged, Flown { truth, measured }| {
        let k = logged.cycle;
        let (dp, dq) = difference(truth, logged);
        // `!= 0.0` holds for a NaN too: a state that went NaN differs.
        if first.is_none() && (dp != 0.0 || dq != 0.0) {
            first = Some(Difference {
                cycle: k,
                wrench_cycle: k.checked_sub(1),
                position_m: dp,
                attitude: dq,
            });
        }
        compared += 1;
        let errors = match recorder.check(k, truth) {
            Ok(e) => e,
            Err(why) => {
                outcome = Outcome::Diverged { cycle: k, why };
                return ControlFlow::Break(());
            }
        };
        let surface = logged.surface.unwrap_or_else(|| {
            // The run's own law gave it, a pure function of the measured
            // state; a fallback's is zero, as the arbiter records it.
            if logged.fallback {
                [0.0; 6]
            } else {
                control.update(k, measured).surface.to_array()
            }
        });
        let applied = command(logged.wrench, logged.unsaturated_or_applied(), surface);
        observe(&recorder.record(k, &errors, measured, &applied));
        ControlFlow::Continue(())
    });
    if let Landed::AtAGap(k) = landed {
        outcome = Outcome::Stopped { cycle: k };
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

/// The measured state the log holds for a cycle, if it holds one.
fn logs_measured(c: &CycleLog) -> Option<plant::Measurement> {
    use plant::nalgebra::{Quaternion, Vector3};
    let m = c.measured?;
    let [w, x, y, z] = m.attitude;
    Some(plant::Measurement {
        position: Vector3::from(m.position),
        attitude: Quaternion::new(w, x, y, z),
        velocity: Vector3::from(m.velocity),
        angular_velocity: Vector3::from(m.angular_velocity),
    })
}
