//! A [`Scenario`]: everything a run needs, in the pure cores' types,
//! built from a checked configuration (`Config::scenario`).

use controller::{Controller, HelixTrajectory};
use plant::rotors::RotorModel;
use plant::{Formulation, NoiseLevels, PlantParams, PlantState};

use super::schema::{LawName, NoisePreset};

/// Everything a run needs, in the pure cores' types, checked.
#[derive(Clone, Debug)]
pub struct Scenario {
    /// Control and integration rate [Hz].
    pub rate_hz: f64,
    /// Number of cycles.
    pub cycles: u64,
    /// Noise seed.
    pub seed: u64,
    /// RK4 steps of the plant per cycle.
    pub plant_substeps: u32,
    /// How the plant and the controller carry the pose.
    pub formulation: Formulation,
    /// Noise preset in use.
    pub noise_preset: NoisePreset,
    /// Noise levels in use.
    pub noise: NoiseLevels,
    /// The simulated vehicle.
    pub plant: PlantParams,
    /// State at t = 0.
    pub initial: PlantState,
    /// Desired trajectory.
    pub trajectory: HelixTrajectory,
    /// The controller.
    pub controller: Controller,
    /// Which law (for the reports).
    pub law: LawName,
    /// The rotor model.
    pub rotors: RotorModel,
}

impl Scenario {
    /// The step length [s].
    #[must_use]
    pub fn step_s(&self) -> f64 {
        1.0 / self.rate_hz
    }

    /// The nominal duration, cycles / rate [s].
    #[must_use]
    pub fn duration_s(&self) -> f64 {
        self.cycles as f64 / self.rate_hz
    }
}
