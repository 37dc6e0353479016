//! External disturbance wrench `F_d = f_d + ε τ_d` (eq. 17), unknown to the
//! controllers.
//!
//! Owns only the wrench as a function of time; time comes in as seconds
//! computed by the caller from its integer clock.

use nalgebra::Vector3;

use crate::dual::DualVector;

/// A disturbance wrench in the body frame (force [N], torque [N·m]).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum Disturbance {
    /// No disturbance.
    #[default]
    None,
    /// A constant wrench.
    Constant(DualVector),
    /// `offset + amplitude · sin(2π frequency t + phase)`, componentwise.
    Sinusoidal {
        /// Constant part [N, N·m].
        offset: DualVector,
        /// Amplitude of each component [N, N·m].
        amplitude: DualVector,
        /// Frequency [Hz].
        frequency_hz: f64,
        /// Phase at t = 0 [rad].
        phase_rad: f64,
    },
}

impl Disturbance {
    /// The wrench at time `t` [s].
    #[inline]
    #[must_use]
    pub fn at(&self, t: f64) -> DualVector {
        match self {
            Self::None => DualVector::zero(),
            Self::Constant(w) => *w,
            Self::Sinusoidal {
                offset,
                amplitude,
                frequency_hz,
                phase_rad,
            } => {
                let s =
                    crate::math::sin(2.0 * core::f64::consts::PI * frequency_hz * t + phase_rad);
                *offset + amplitude.scale(s)
            }
        }
    }

    /// True for [`Disturbance::None`], or a wrench that is zero at all times.
    #[must_use]
    pub fn is_none(&self) -> bool {
        match self {
            Self::None => true,
            Self::Constant(w) => w.to_array().iter().all(|x| *x == 0.0),
            Self::Sinusoidal {
                offset, amplitude, ..
            } => offset
                .to_array()
                .iter()
                .chain(amplitude.to_array().iter())
                .all(|x| *x == 0.0),
        }
    }
}

/// Gravity `m g` along `-z` of the inertial frame, as a vector [N].
#[inline]
#[must_use]
pub fn weight(mass: f64, gravity: f64) -> Vector3<f64> {
    Vector3::new(0.0, 0.0, -mass * gravity)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sinusoid_has_its_amplitude_at_a_quarter_period() {
        let d = Disturbance::Sinusoidal {
            offset: DualVector::from_array([1.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
            amplitude: DualVector::from_array([0.0, 2.0, 0.0, 0.0, 0.0, 0.5]),
            frequency_hz: 0.5,
            phase_rad: 0.0,
        };
        let w = d.at(0.5).to_array();
        assert!((w[0] - 1.0).abs() < 1e-15 && (w[1] - 2.0).abs() < 1e-15);
        assert!((w[5] - 0.5).abs() < 1e-15);
        assert!(!d.is_none() && Disturbance::None.is_none());
    }
}
