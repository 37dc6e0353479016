//! The dual mass operator `M = m d/dε + ε J` (eqs. 18-20).
//!
//! Owns the mass and inertia of a rigid body and the two maps between a dual
//! velocity (or acceleration) `ω + ε v` and a dual wrench `f + ε τ`. All
//! quantities are in the body frame.

use nalgebra::{Matrix3, Vector3};

use crate::dual::DualVector;

/// Mass properties of a rigid body about its centre of mass.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MassProperties {
    /// Total mass m [kg].
    pub mass: f64,
    /// Inertia matrix J about the centre of mass, body frame [kg·m²].
    pub inertia: Matrix3<f64>,
    /// `J⁻¹`, kept beside `J` so no step inverts a matrix.
    inertia_inverse: Matrix3<f64>,
    /// `1/m`, kept beside `m` so no step divides by it.
    mass_inverse: f64,
}

impl MassProperties {
    /// Mass [kg] and inertia [kg·m²]; `None` when the mass is not positive and
    /// finite or the inertia is singular.
    #[must_use]
    pub fn try_new(mass: f64, inertia: Matrix3<f64>) -> Option<Self> {
        if !(mass.is_finite() && mass > 0.0) {
            return None;
        }
        let inertia_inverse = inertia.try_inverse()?;
        Some(Self {
            mass,
            inertia,
            inertia_inverse,
            mass_inverse: 1.0 / mass,
        })
    }

    /// Mass [kg] and the diagonal of the inertia [kg·m²]; `None` as for
    /// [`Self::try_new`].
    #[must_use]
    pub fn try_diagonal(mass: f64, inertia_diagonal: Vector3<f64>) -> Option<Self> {
        Self::try_new(mass, Matrix3::from_diagonal(&inertia_diagonal))
    }

    /// `J⁻¹` [1/(kg·m²)].
    #[inline]
    #[must_use]
    pub fn inertia_inverse(&self) -> &Matrix3<f64> {
        &self.inertia_inverse
    }

    /// `1/m` [1/kg].
    #[inline]
    #[must_use]
    pub fn mass_inverse(&self) -> f64 {
        self.mass_inverse
    }

    /// `M(a_r + ε a_d) = m a_d + ε J a_r`: a dual acceleration (angular,
    /// linear) to the wrench (force, torque) that produces it.
    #[inline]
    #[must_use]
    pub fn apply(&self, a: &DualVector) -> DualVector {
        DualVector::new(self.mass * a.du, self.inertia * a.re)
    }

    /// `M⁻¹(f + ε τ) = J⁻¹ τ + ε f/m` (eq. 19).
    #[inline]
    #[must_use]
    pub fn apply_inverse(&self, w: &DualVector) -> DualVector {
        DualVector::new(self.inertia_inverse * w.du, w.re / self.mass)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inverse_undoes_the_operator() {
        // Eq. 20: M⁻¹(M V) = V.
        let m = MassProperties::try_diagonal(1.282, Vector3::new(4.586e-3, 4.856e-3, 8.801e-3))
            .expect("valid body");
        let v = DualVector::from_array([0.1, -0.2, 0.3, 1.0, 2.0, -3.0]);
        let back = m.apply_inverse(&m.apply(&v));
        assert!((back - v).to_array().iter().all(|x| x.abs() < 1e-15));
    }

    #[test]
    fn invalid_bodies_are_refused() {
        assert!(MassProperties::try_diagonal(0.0, Vector3::new(1.0, 1.0, 1.0)).is_none());
        assert!(MassProperties::try_diagonal(f64::NAN, Vector3::new(1.0, 1.0, 1.0)).is_none());
        assert!(MassProperties::try_diagonal(1.0, Vector3::new(1.0, 0.0, 1.0)).is_none());
    }
}
