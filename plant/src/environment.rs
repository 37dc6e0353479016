//! What the vehicle meets besides its own commands: the air it flies
//! through (a steady wind, Dryden gusts, the drag of the velocity relative
//! to the air) and rotors that make less thrust than commanded (MATH.md
//! D25, D26). Pure: time and altitude come in as numbers, the gusts from a
//! seeded [`Dryden`] of their own.

use nalgebra::Vector3;

use crate::dryden::{Dryden, Scales, Severity};
use crate::dual::DualVector;
use crate::rotors::{RotorModel, ROTORS};

/// Aerodynamic drag of the airframe on the velocity relative to the air,
/// per body axis: `F = −(k₁ v + k₂ |v| v)`, the rotors' induced drag
/// (linear) and the body's parasitic drag (quadratic).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Drag {
    /// Linear coefficients, body x, y, z [N/(m/s)].
    pub linear_n_per_mps: [f64; 3],
    /// Quadratic coefficients `½ ρ C_d A`, body x, y, z [N/(m/s)²].
    pub quadratic_n_per_mps2: [f64; 3],
}

impl Default for Drag {
    /// Estimates for Table 3's 1.3-kg coaxial octorotor (MATH.md D25).
    fn default() -> Self {
        Self {
            linear_n_per_mps: [0.5, 0.5, 0.1],
            quadratic_n_per_mps2: [0.02, 0.02, 0.06],
        }
    }
}

impl Drag {
    /// The drag force, body frame [N], for the body's velocity relative to
    /// the air `v` (body frame) [m/s].
    #[must_use]
    pub fn force(&self, v: &Vector3<f64>) -> Vector3<f64> {
        Vector3::from_fn(|i, _| {
            -(self.linear_n_per_mps[i] * v[i] + self.quadratic_n_per_mps2[i] * v[i].abs() * v[i])
        })
    }
}

/// A steady wind and, if asked, Dryden turbulence about it.
#[derive(Clone, Debug)]
pub struct Wind {
    steady: Vector3<f64>,
    turbulence: Option<(Severity, Dryden)>,
}

impl Wind {
    /// `steady` (inertial frame) [m/s], with `turbulence` of that severity,
    /// its noise seeded by `seed`.
    #[must_use]
    pub fn new(steady: Vector3<f64>, turbulence: Option<Severity>, seed: u64) -> Self {
        Self {
            steady,
            turbulence: turbulence.map(|s| (s, Dryden::new(seed))),
        }
    }

    /// The wind after `h` seconds more, inertial frame [m/s], at
    /// `altitude_m` for a vehicle moving at `velocity` (inertial): the
    /// steady part plus the gust, whose `u` is along the steady wind
    /// (along x in still air) and `w` vertical.
    pub fn step(&mut self, h: f64, altitude_m: f64, velocity: &Vector3<f64>) -> Vector3<f64> {
        let Some((severity, dryden)) = &mut self.turbulence else {
            return self.steady;
        };
        let airspeed = (self.steady - velocity).norm();
        let scales = Scales::low_altitude(altitude_m, severity.wind_at_6m_mps());
        let [u, v, w] = dryden.step(h, airspeed, &scales);
        let horizontal = Vector3::new(self.steady.x, self.steady.y, 0.0);
        let along = if horizontal.norm() > 1e-9 {
            horizontal.normalize()
        } else {
            Vector3::x()
        };
        let across = Vector3::z().cross(&along);
        self.steady + along * u + across * v + Vector3::z() * w
    }
}

/// Each rotor's share of its commanded thrust, 1 when healthy, 0 stopped.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RotorHealth {
    /// Efficiency of rotors 1-8 (index 0-7), in `[0, 1]`.
    pub efficiency: [f64; ROTORS],
}

impl Default for RotorHealth {
    fn default() -> Self {
        Self {
            efficiency: [1.0; ROTORS],
        }
    }
}

impl RotorHealth {
    /// True when every rotor is whole.
    #[must_use]
    pub fn healthy(&self) -> bool {
        self.efficiency.iter().all(|&e| e == 1.0)
    }

    /// Thrusts as the rotors make them (a motor-level board's commands):
    /// each scaled by its efficiency; its reaction torque follows.
    #[must_use]
    pub fn thrusts(&self, commanded: &[f64; ROTORS]) -> [f64; ROTORS] {
        core::array::from_fn(|j| commanded[j] * self.efficiency[j])
    }

    /// The wrench the vehicle feels when the loop applies `w` (the paper's
    /// 6-D wrench, D15): the thrusts the allocation gives each rotor for it,
    /// less what the faulty rotors do not make, through the rotor geometry.
    /// `f_x`, `f_y` (which no rotor makes) are kept as applied.
    #[must_use]
    pub fn wrench(&self, model: &RotorModel, w: &DualVector) -> DualVector {
        if self.healthy() {
            return *w;
        }
        let share = model.inverse(w);
        let missing: [f64; ROTORS] =
            core::array::from_fn(|j| (self.efficiency[j] - 1.0) * share[j]);
        *w + model.forward(&missing)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rotors::RotorParams;

    fn model() -> RotorModel {
        RotorModel::try_new(RotorParams::default()).expect("valid")
    }

    #[test]
    fn drag_opposes_the_relative_velocity_linearly_then_quadratically() {
        let d = Drag::default();
        let f = d.force(&Vector3::new(2.0, -1.0, 0.0));
        assert!((f.x - -(0.5 * 2.0 + 0.02 * 4.0)).abs() < 1e-15, "{f}");
        assert!((f.y - (0.5 + 0.02)).abs() < 1e-15, "{f}");
        assert_eq!(f.z, 0.0);
        assert_eq!(d.force(&Vector3::zeros()), Vector3::zeros());
    }

    #[test]
    fn a_steady_wind_is_steady_and_turbulence_wanders_about_it() {
        let steady = Vector3::new(0.0, 5.0, 0.0);
        let mut calm = Wind::new(steady, None, 1);
        assert_eq!(calm.step(0.001, 10.0, &Vector3::zeros()), steady);
        let mut gusty = Wind::new(steady, Some(Severity::Moderate), 1);
        let mut mean = Vector3::zeros();
        let n = 200_000;
        for _ in 0..n {
            mean += gusty.step(0.01, 10.0, &Vector3::zeros());
        }
        mean /= f64::from(n);
        // Over 2000 s the gusts average out: within 4 standard errors of
        // the mean of a process with correlation time T (2 T σ² / 2000 s).
        let scales = Scales::low_altitude(10.0, Severity::Moderate.wind_at_6m_mps());
        let t = scales.length_m[0] / 5.0;
        let bound = 4.0 * scales.sigma_mps[0] * (2.0 * t / 2000.0).sqrt();
        assert!((mean - steady).norm() < bound, "{mean} (bound {bound})");
        assert!(bound < 0.5 * scales.sigma_mps[0], "{bound}");
        assert_ne!(gusty.step(0.01, 10.0, &Vector3::zeros()), steady);
    }

    #[test]
    fn a_stopped_rotor_takes_its_share_of_the_wrench_away() {
        let m = model();
        let hover = DualVector::new(Vector3::new(0.3, -0.2, 12.58), Vector3::zeros());
        let healthy = RotorHealth::default();
        assert_eq!(healthy.wrench(&m, &hover), hover);
        let mut one_off = RotorHealth::default();
        one_off.efficiency[2] = 0.0;
        let felt = one_off.wrench(&m, &hover);
        // Rotor 3 carried an eighth of the hover thrust; without it the
        // vehicle feels less lift and a torque about its arm; f_x, f_y stay.
        assert!((felt.re.z - 12.58 * 7.0 / 8.0).abs() < 1e-9, "{felt:?}");
        assert!(felt.du.norm() > 0.01, "{felt:?}");
        assert_eq!((felt.re.x, felt.re.y), (0.3, -0.2));
        // The same as stopping it at the motor level.
        let share = m.inverse(&hover);
        let direct = m.forward(&one_off.thrusts(&share));
        assert!((direct.re.z - felt.re.z).abs() < 1e-9);
        assert!((direct.du - felt.du).norm() < 1e-9);
    }
}
