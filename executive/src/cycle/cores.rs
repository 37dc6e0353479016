//! The three parts of one cycle, each a thin core over the pure crates, so
//! that the one-process `sim` and the multi-process `run` execute the very
//! same arithmetic in the same order and give the same numbers bit for bit.
//!
//! - [`PlantCore`]: integrates the vehicle (in the scenario's formulation)
//!   over the last cycle with the applied wrench, then samples its true and
//!   its measured (noisy) state;
//! - [`ControllerCore`]: forms the relative state against the desired pose at
//!   `t_k` and runs the control law;
//! - [`Recorder`]: the executive's record of a cycle: divergence checks, the
//!   true tracking errors, metrics and rotor figures.
//!
//! None of them reads a clock or allocates.

use controller::{
    relative_pose, Command, Controller, DesiredState, HelixTrajectory, RelativeState,
};
use logs::MetricsAccumulator;
use plant::ground::Ground;
use plant::nalgebra::Vector3;
use plant::rotors::{RotorModel, RotorReport};
use plant::twistor::mrp_from_quaternion;
use plant::{DualVector, Formulation, Measurement, MeasurementNoise, PlantParams, Vehicle};

use super::faults::PlantFaults;
use super::outcome::{
    CycleRecord, Divergence, Outcome, Pose, RotorSummary, RunResult, TrueErrors,
    DIVERGENCE_DISTANCE_M,
};
use crate::config::Scenario;

/// The simulated vehicle.
#[derive(Clone, Debug)]
pub struct PlantCore {
    params: PlantParams,
    state: Vehicle,
    noise: MeasurementNoise,
    rate_hz: f64,
    substeps: u32,
    ground: Option<Ground>,
    /// The fault schedule's effects; `None` in a run without faults.
    faults: Option<PlantFaults>,
}

impl PlantCore {
    /// The vehicle at the scenario's initial state.
    #[must_use]
    pub fn new(s: &Scenario) -> Self {
        Self {
            params: s.plant,
            state: Vehicle::new(s.formulation, &s.initial),
            noise: MeasurementNoise::new(s.noise, s.seed),
            rate_hz: s.rate_hz,
            substeps: s.plant_substeps.max(1),
            ground: s.ground,
            faults: PlantFaults::new(s),
        }
    }

    /// Integrates `[t_k, t_{k+1}]` with `applied` held, in `substeps` RK4
    /// steps, the ground (if any) acting after each.
    pub fn advance(&mut self, k: u64, applied: &DualVector) {
        let h = 1.0 / self.rate_hz;
        if self.substeps == 1 {
            self.step(k, applied, k as f64 / self.rate_hz, h);
        } else {
            let n = f64::from(self.substeps);
            let sub = h / n;
            let t0 = k as f64 / self.rate_hz;
            for j in 0..self.substeps {
                self.step(k, applied, t0 + f64::from(j) * sub, sub);
            }
        }
    }

    fn step(&mut self, cycle: u64, applied: &DualVector, t: f64, h: f64) {
        let felt = match &mut self.faults {
            Some(f) => f.felt(cycle, applied, &self.state.measure(), h),
            None => *applied,
        };
        let Some(ground) = &self.ground else {
            self.state.step(&self.params, &felt, t, h);
            return;
        };
        let before = self.state.measure();
        self.state.step(&self.params, &felt, t, h);
        self.state.rest_on(ground, &before, h);
    }

    /// Gravity [m/s²], for the specific force of consecutive states
    /// (`plant::sensors::specific_force`).
    #[must_use]
    pub fn gravity(&self) -> f64 {
        self.params.gravity
    }

    /// Brings the vehicle to `t_cycle`: integrates the cycle before it with
    /// `applied`, the wrench the executive applied there. Nothing for the
    /// first cycle of a run (`first`) or for cycle 0, before which nothing
    /// was applied, however the release is marked.
    pub fn integrate_to(&mut self, cycle: u64, first: bool, applied: &DualVector) {
        if first {
            return;
        }
        if let Some(previous) = cycle.checked_sub(1) {
            self.advance(previous, applied);
        }
    }

    /// The true state now, as a sensor without noise would report it.
    #[must_use]
    pub fn truth(&self) -> Measurement {
        self.state.measure()
    }

    /// The measured state of cycle `cycle`: `truth` with the next draw of
    /// seeded noise, and the schedule's `pose` faults acting then.
    pub fn measure(&mut self, cycle: u64, truth: &Measurement) -> Measurement {
        let mut m = self.noise.corrupt(truth);
        if let Some(f) = &mut self.faults {
            f.pose(cycle, &mut m);
        }
        m
    }

    /// True when the state is finite.
    #[must_use]
    pub fn is_finite(&self) -> bool {
        self.state.is_finite()
    }

    /// With a fault schedule: the air's velocity the last step ended in
    /// [m/s] (zero in still air); `None` without faults.
    #[must_use]
    pub fn wind(&self) -> Option<[f64; 3]> {
        self.faults.as_ref().map(PlantFaults::air)
    }
}

/// The control side: desired pose, relative state, control law.
#[derive(Clone, Debug)]
pub struct ControllerCore {
    trajectory: HelixTrajectory,
    controller: Controller,
    formulation: Formulation,
    rate_hz: f64,
}

impl ControllerCore {
    /// The scenario's controller.
    #[must_use]
    pub fn new(s: &Scenario) -> Self {
        Self {
            trajectory: s.trajectory,
            controller: s.controller,
            formulation: s.formulation,
            rate_hz: s.rate_hz,
        }
    }

    /// The command for cycle `k` from the measured state.
    pub fn update(&mut self, k: u64, measured: &Measurement) -> Command {
        let desired = self.trajectory.at(k as f64 / self.rate_hz);
        self.update_against(measured, &desired)
    }

    /// The command from the measured state against `desired`, the desired
    /// pose of the cycle (for a caller that has it already).
    pub fn update_against(&mut self, measured: &Measurement, desired: &DesiredState) -> Command {
        let relative = RelativeState::in_formulation(self.formulation, measured, desired);
        self.controller.command(&relative)
    }
}

/// The executive's record of the run.
#[derive(Clone, Debug)]
pub struct Recorder {
    trajectory: HelixTrajectory,
    /// Free flight: the errors are taken from this fixed pose (home, as the
    /// vehicle starts) instead of the trajectory.
    home: Option<controller::DesiredState>,
    rotors: RotorModel,
    rate_hz: f64,
    metrics: MetricsAccumulator,
    rotor_summary: RotorSummary,
}

impl Recorder {
    /// An empty record for the scenario.
    #[must_use]
    pub fn new(s: &Scenario) -> Self {
        let start = s.initial.measure();
        let home =
            (s.kind == crate::config::ScenarioKind::Free).then(|| controller::DesiredState {
                attitude: start.attitude,
                position: start.position,
                velocity: Vector3::zeros(),
                acceleration: Vector3::zeros(),
                angular_velocity: Vector3::zeros(),
                angular_acceleration: Vector3::zeros(),
            });
        Self {
            trajectory: s.trajectory,
            home,
            rotors: s.rotors,
            rate_hz: s.rate_hz,
            metrics: MetricsAccumulator::new(s.rate_hz, s.cycles),
            rotor_summary: RotorSummary::default(),
        }
    }

    /// The true errors of cycle `k`, or why the run cannot go on: a state
    /// that is not finite, or one farther than [`DIVERGENCE_DISTANCE_M`]
    /// from the desired pose (in free flight, from home).
    pub fn check(&self, k: u64, truth: &Measurement) -> Result<TrueErrors, Divergence> {
        self.check_against(truth, &self.desired(k))
    }

    /// The pose the errors of cycle `k` are taken from: the trajectory's at
    /// `t_k`, or home in free flight.
    #[must_use]
    pub fn desired(&self, k: u64) -> DesiredState {
        self.home
            .unwrap_or_else(|| self.trajectory.at(k as f64 / self.rate_hz))
    }

    /// [`Self::check`] against `desired`, the pose of [`Self::desired`].
    pub fn check_against(
        &self,
        truth: &Measurement,
        desired: &DesiredState,
    ) -> Result<TrueErrors, Divergence> {
        if !truth.is_finite() {
            return Err(Divergence::NonFiniteState);
        }
        let (q_bd, r_bd) = relative_pose(truth, desired);
        let distance = r_bd.norm();
        if distance > DIVERGENCE_DISTANCE_M {
            return Err(Divergence::TooFar(distance));
        }
        Ok(TrueErrors {
            position: r_bd,
            attitude: mrp_from_quaternion(&q_bd),
            vehicle: Pose {
                position: truth.position,
                attitude: truth.attitude,
            },
            desired: Pose {
                position: desired.position,
                attitude: desired.attitude,
            },
        })
    }

    /// Records cycle `k` with the command whose wrench is applied.
    pub fn record(
        &mut self,
        k: u64,
        errors: &TrueErrors,
        measured: &Measurement,
        command: &Command,
    ) -> CycleRecord {
        self.record_actuation(k, errors, measured, command, None)
    }

    /// Records cycle `k`; under a motor-level board `motors` holds the motor
    /// commands applied and the rotor speeds they gave, which the record
    /// reports instead of an allocation of the wrench.
    pub fn record_actuation(
        &mut self,
        k: u64,
        errors: &TrueErrors,
        measured: &Measurement,
        command: &Command,
        motors: Option<(&[f64; 8], &[f64; 8])>,
    ) -> CycleRecord {
        let report = match motors {
            None => self.rotors.allocate(&command.wrench),
            Some((_, speeds)) => self.turning(speeds),
        };
        if !report.feasible {
            self.rotor_summary.infeasible_cycles += 1;
        }
        for s in report.rotor_speed {
            self.rotor_summary.max_rotor_speed_radps =
                self.rotor_summary.max_rotor_speed_radps.max(s);
        }
        self.metrics.push(
            k,
            errors.position.into(),
            errors.attitude.into(),
            command.wrench.to_array(),
        );
        CycleRecord {
            k,
            t: k as f64 / self.rate_hz,
            position_error: errors.position,
            attitude_error: errors.attitude,
            vehicle: errors.vehicle,
            desired: errors.desired,
            measured: *measured,
            command: *command,
            rotors: report,
            motors: motors.map(|(u, _)| *u),
            sensors: None,
            environment: None,
        }
    }

    /// The report of rotors turning at `speeds`.
    fn turning(&self, speeds: &[f64; 8]) -> RotorReport {
        let k = self.rotors.params().thrust_coefficient;
        let mut axis_thrust = [0.0; 4];
        for (j, s) in speeds.iter().enumerate() {
            axis_thrust[j / 2] += k * s * s;
        }
        RotorReport {
            axis_thrust,
            rotor_speed: *speeds,
            unrealised_force: Vector3::zeros(),
            feasible: true,
        }
    }

    /// Cycles recorded so far.
    #[must_use]
    pub fn cycles(&self) -> u64 {
        self.metrics.cycles()
    }

    /// The run's result.
    #[must_use]
    pub fn finish(&self, outcome: Outcome) -> RunResult {
        RunResult {
            outcome,
            cycles_run: self.metrics.cycles(),
            metrics: self.metrics.finish(outcome == Outcome::Completed),
            rotors: self.rotor_summary,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;

    #[test]
    fn integrating_to_cycle_0_or_a_first_cycle_leaves_the_vehicle_where_it_starts() {
        let s = Config::default().scenario("<test>").expect("scenario");
        let push = DualVector::from_array([5.0, 0.0, 30.0, 0.0, 0.1, 0.0]);
        let start = PlantCore::new(&s).truth();
        let mut p = PlantCore::new(&s);
        p.integrate_to(0, false, &push);
        assert_eq!(
            p.truth(),
            start,
            "cycle 0 not marked FIRST: no step, no panic"
        );
        p.integrate_to(7, true, &push);
        assert_eq!(p.truth(), start);
        p.integrate_to(1, false, &push);
        let mut q = PlantCore::new(&s);
        q.advance(0, &push);
        assert_eq!(p.truth(), q.truth(), "cycle 1 integrates cycle 0");
        assert_ne!(p.truth(), start);
    }
}
