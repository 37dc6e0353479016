//! Output-only rotor model: per-axis thrusts and rotor speeds from the applied
//! wrench (eqs. 21-26 as read in MATH.md D15, D21). Reported, never fed back.
//!
//! The printed eqs. 24-26 cannot be used as they stand: eq. 24 multiplies
//! forces by the arm length (N·m where N is meant), a 6×4 map cannot make an
//! arbitrary 6-D wrench, eq. 23 takes the difference of a coaxial pair where
//! the axis thrust is the sum, and eqs. 22 and 25 disagree on the yaw moment.
//! The project's reading, with every rotor thrust `T_j = k_f Ω_j²` along body
//! `+z`:
//!
//! - force rows (the fix of eq. 24): `f_x = f_y = 0` (parallel rotor axes make
//!   no lateral force; the l and 1/√2 factors are dropped), `f_z = Σ T_j`, so
//!   that hover is `m g` shared by eight rotors (D21: ≈396 rad/s each);
//! - roll and pitch rows as eq. 25 on the axis thrusts `F_i = T_{2i-1} + T_{2i}`:
//!   `τ_x = l (F_2 - F_4)`, `τ_y = l (F_1 - F_3)`;
//! - yaw as eq. 22's third row: `τ_z = C_M Σ s_j T_j`, signs
//!   `s = [+, -, -, +, +, -, -, +]` (upper and lower rotors counter-rotate).
//!
//! The eight thrusts are the minimum-norm least-squares solution of those four
//! rows; the lateral force the rotors cannot make is reported as a residual,
//! and the solution is flagged infeasible when a rotor would need negative
//! thrust or more than its speed limit.

use nalgebra::{Matrix4, SMatrix, Vector3, Vector4};

use crate::dual::DualVector;

/// Signs of each rotor's reaction torque in the yaw row (eq. 22).
const YAW_SIGN: [f64; 8] = [1.0, -1.0, -1.0, 1.0, 1.0, -1.0, -1.0, 1.0];

/// Parameters of the rotor model (MATH.md D21; the paper gives none but C_M).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RotorParams {
    /// Distance from the centre to each coaxial pair [m].
    pub arm_length_m: f64,
    /// `k_f = C_T ρ D_p⁴` in `T = k_f Ω²` [N·s²].
    pub thrust_coefficient: f64,
    /// Yaw moment per newton of rotor thrust, `C_M` [m].
    pub moment_coefficient_m: f64,
    /// Largest rotor speed [rad/s].
    pub max_speed_radps: f64,
}

impl Default for RotorParams {
    fn default() -> Self {
        Self {
            arm_length_m: 0.225,
            thrust_coefficient: 1.0e-5,
            moment_coefficient_m: 0.01129,
            max_speed_radps: 1100.0,
        }
    }
}

/// What the rotors would have to do to make a wrench.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RotorReport {
    /// Per-axis thrusts `F_1..F_4`, each the sum of its coaxial pair [N].
    pub axis_thrust: [f64; 4],
    /// Rotor speeds `Ω_1..Ω_8` [rad/s]; a rotor asked for negative thrust is
    /// reported at 0.
    pub rotor_speed: [f64; 8],
    /// The part of the force the rotors cannot make (`f_x`, `f_y`) [N].
    pub unrealised_force: Vector3<f64>,
    /// False when a rotor would need negative thrust or exceed its speed limit.
    pub feasible: bool,
}

/// The allocation of [`RotorParams`], its pseudo-inverse computed once.
#[derive(Clone, Copy, Debug)]
pub struct RotorModel {
    params: RotorParams,
    /// Maps `[f_z, τ_x, τ_y, τ_z]` to the eight rotor thrusts.
    pseudo_inverse: SMatrix<f64, 8, 4>,
}

impl RotorModel {
    /// The model; `None` when a parameter is not positive and finite.
    #[must_use]
    pub fn try_new(params: RotorParams) -> Option<Self> {
        let all = [
            params.arm_length_m,
            params.thrust_coefficient,
            params.moment_coefficient_m,
            params.max_speed_radps,
        ];
        if !all.iter().all(|x| x.is_finite() && *x > 0.0) {
            return None;
        }
        let (l, cm) = (params.arm_length_m, params.moment_coefficient_m);
        let mut a = SMatrix::<f64, 4, 8>::zeros();
        for j in 0..8 {
            let axis = j / 2; // rotors 2i-1, 2i form axis i (0-based here)
            a[(0, j)] = 1.0;
            a[(1, j)] = l * [0.0, 1.0, 0.0, -1.0][axis];
            a[(2, j)] = l * [1.0, 0.0, -1.0, 0.0][axis];
            a[(3, j)] = cm * YAW_SIGN[j];
        }
        let gram: Matrix4<f64> = a * a.transpose();
        let pseudo_inverse = a.transpose() * gram.try_inverse()?;
        Some(Self {
            params,
            pseudo_inverse,
        })
    }

    /// The parameters.
    #[must_use]
    pub fn params(&self) -> &RotorParams {
        &self.params
    }

    /// Rotor thrusts and speeds for the body wrench `w = f + ε τ`.
    #[must_use]
    pub fn allocate(&self, w: &DualVector) -> RotorReport {
        let target = Vector4::new(w.re.z, w.du.x, w.du.y, w.du.z);
        let thrust = self.pseudo_inverse * target;
        let mut rotor_speed = [0.0; 8];
        let mut axis_thrust = [0.0; 4];
        let mut feasible = true;
        for j in 0..8 {
            let t = thrust[j];
            axis_thrust[j / 2] += t;
            if t < 0.0 {
                feasible = false;
            } else {
                let s = crate::math::sqrt(t / self.params.thrust_coefficient);
                feasible &= s <= self.params.max_speed_radps;
                rotor_speed[j] = s;
            }
        }
        RotorReport {
            axis_thrust,
            rotor_speed,
            unrealised_force: Vector3::new(w.re.x, w.re.y, 0.0),
            feasible,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model() -> RotorModel {
        RotorModel::try_new(RotorParams::default()).expect("default parameters are valid")
    }

    #[test]
    fn hover_shares_the_weight_equally() {
        let w = DualVector::new(Vector3::new(0.0, 0.0, 1.282 * 9.81), Vector3::zeros());
        let r = model().allocate(&w);
        for s in r.rotor_speed {
            assert!((s - 396.5).abs() < 0.5, "speed {s}");
        }
        assert!(r.feasible);
        assert!((r.axis_thrust.iter().sum::<f64>() - 1.282 * 9.81).abs() < 1e-12);
    }

    #[test]
    fn allocation_reproduces_the_wrench_it_can_make() {
        let m = model();
        let w = DualVector::new(Vector3::new(3.0, -2.0, 14.0), Vector3::new(0.1, -0.2, 0.05));
        let r = m.allocate(&w);
        let p = m.params();
        let f = r.axis_thrust;
        assert!((f.iter().sum::<f64>() - 14.0).abs() < 1e-12);
        assert!((p.arm_length_m * (f[1] - f[3]) - 0.1).abs() < 1e-12);
        assert!((p.arm_length_m * (f[0] - f[2]) + 0.2).abs() < 1e-12);
        assert_eq!(r.unrealised_force, Vector3::new(3.0, -2.0, 0.0));
    }

    #[test]
    fn a_downward_force_is_infeasible() {
        let w = DualVector::new(Vector3::new(0.0, 0.0, -1.0), Vector3::zeros());
        assert!(!model().allocate(&w).feasible);
    }

    #[test]
    fn invalid_parameters_are_refused() {
        let p = RotorParams {
            arm_length_m: 0.0,
            ..RotorParams::default()
        };
        assert!(RotorModel::try_new(p).is_none());
    }
}
