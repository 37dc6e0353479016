//! Pose-tracking control laws for the coaxial octorotor.
//!
//! Pure and `no_std`-capable: no clock, no I/O, no allocation. A law reads a
//! [`RelativeState`] (the measured state relative to the desired one, with the
//! desired feed-forward) and returns a body-frame wrench `f + ε τ` [N, N·m].
//!
//! - [`reference`]: the desired pose and its derivatives (eqs. 49-50);
//! - [`relative`]: measured absolute state + desired state -> relative state;
//! - [`laws`]: FDSM, LSM, FSM and PD, and their shared model compensation;
//! - this module: the [`ControlLaw`] trait, saturation and [`Controller`],
//!   which picks a law at run time without allocation.
#![cfg_attr(not(feature = "std"), no_std)]

pub mod laws;
pub mod reference;
pub mod relative;

pub use laws::{ControlModel, CoshTerm, Fdsm, Fsm, Lsm, Pd, PdError, PowMode};
pub use plant::Formulation;
pub use reference::{DesiredState, HelixTrajectory};
pub use relative::{relative_pose, RelativePose, RelativeState};

use plant::DualVector;

/// What one control update produces.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Command {
    /// The wrench to apply, after saturation, body frame [N, N·m].
    pub wrench: DualVector,
    /// The wrench the law asked for before saturation [N, N·m].
    pub unsaturated: DualVector,
    /// The sliding variable s (for PD: the error term `c e`), six components.
    pub surface: DualVector,
}

/// One control law: relative state in, wrench out.
pub trait ControlLaw {
    /// The unsaturated wrench [N, N·m] and the sliding variable for `x`.
    fn update(&mut self, x: &RelativeState) -> (DualVector, DualVector);
}

/// Per-axis limits of the applied wrench.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limits {
    /// Largest |f_i| on each body axis [N].
    pub force_n: f64,
    /// Largest |τ_i| on each body axis [N·m].
    pub torque_nm: f64,
}

impl Default for Limits {
    /// Table 3: ±100 N, ±1 N·m.
    fn default() -> Self {
        Self {
            force_n: 100.0,
            torque_nm: 1.0,
        }
    }
}

impl Limits {
    /// Clips each axis. A non-finite component stays non-finite, so the caller
    /// can still see it.
    #[inline]
    #[must_use]
    pub fn saturate(&self, w: &DualVector) -> DualVector {
        let (f, t) = (self.force_n, self.torque_nm);
        DualVector::new(w.re.map(|x| x.clamp(-f, f)), w.du.map(|x| x.clamp(-t, t)))
    }

    /// True when every component is finite and within the limits.
    #[must_use]
    pub fn admits(&self, w: &DualVector) -> bool {
        w.re.iter()
            .all(|x| x.is_finite() && x.abs() <= self.force_n)
            && w.du
                .iter()
                .all(|x| x.is_finite() && x.abs() <= self.torque_nm)
    }
}

/// Which law a [`Controller`] runs, with its gains.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Law {
    /// Finite-time double-hyperbolic sliding mode.
    Fdsm(Fdsm),
    /// Linear sliding mode.
    Lsm(Lsm),
    /// Fuzzy sliding mode.
    Fsm(Fsm),
    /// PD with model compensation.
    Pd(Pd),
}

impl Law {
    /// The law's short name: `fdsm`, `lsm`, `fsm` or `pd`.
    #[must_use]
    pub fn name(&self) -> &'static str {
        match self {
            Self::Fdsm(_) => "fdsm",
            Self::Lsm(_) => "lsm",
            Self::Fsm(_) => "fsm",
            Self::Pd(_) => "pd",
        }
    }
}

/// A control law with its model and limits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Controller {
    /// The law and its gains.
    pub law: Law,
    /// The controller's model of the vehicle.
    pub model: ControlModel,
    /// Saturation of the applied wrench.
    pub limits: Limits,
}

impl ControlLaw for Controller {
    #[inline]
    fn update(&mut self, x: &RelativeState) -> (DualVector, DualVector) {
        let (acc, s) = match &self.law {
            Law::Fdsm(l) => l.acceleration(x),
            Law::Lsm(l) => l.acceleration(x),
            Law::Fsm(l) => l.acceleration(x),
            Law::Pd(l) => l.acceleration(x),
        };
        (self.model.wrench_for(x, &acc), s)
    }
}

impl Controller {
    /// One update: the law's wrench, saturated.
    #[inline]
    pub fn command(&mut self, x: &RelativeState) -> Command {
        let (unsaturated, surface) = self.update(x);
        Command {
            wrench: self.limits.saturate(&unsaturated),
            unsaturated,
            surface,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use plant::nalgebra::Vector3;

    #[test]
    fn saturation_clips_each_axis_and_keeps_nan_visible() {
        let l = Limits::default();
        let w = DualVector::new(
            Vector3::new(150.0, -150.0, 5.0),
            Vector3::new(2.0, -0.5, f64::NAN),
        );
        let s = l.saturate(&w);
        assert_eq!(s.re, Vector3::new(100.0, -100.0, 5.0));
        assert_eq!((s.du.x, s.du.y), (1.0, -0.5));
        assert!(s.du.z.is_nan());
        assert!(!l.admits(&s));
        assert!(l.admits(&DualVector::zero()));
    }
}
