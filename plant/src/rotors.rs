//! The rotor geometry and its two directions: the body wrench the eight
//! rotor thrusts make (`forward`), and the thrusts that make a given wrench
//! (`allocate`, eqs. 21-26 as read in MATH.md D15, D21).
//!
//! The printed eqs. 24-26 cannot be used as they stand: eq. 24 multiplies
//! forces by the arm length (N·m where N is meant), a 6×4 map cannot make an
//! arbitrary 6-D wrench, eq. 23 takes the difference of a coaxial pair where
//! the axis thrust is the sum, eqs. 22 and 25 disagree on the yaw moment, and
//! eq. 25's roll and pitch rows put the arms on the body axes (a "+") while
//! the text and eq. 24 say "X". The project settles on one geometry, the X of
//! D21 that `logs`' drawing of the vehicle also uses:
//!
//! - body frame x forward, y left, z up; every rotor thrust `T_j = k_f Ω_j²`
//!   acts along body `+z` (parallel rotor axes make no lateral force);
//! - axis `i = 1..4` (the coaxial pair of rotors `2i-1` upper, `2i` lower)
//!   sits at `l (cos θ_i, sin θ_i, 0)` with `θ_i = 45° + (i-1)·90°`, counted
//!   from body x towards body y: axis 1 front-left, 2 rear-left, 3
//!   rear-right, 4 front-right;
//! - the thrust at `(x, y)` makes `τ_x = y T`, `τ_y = -x T`;
//! - yaw as eq. 22's third row: `τ_z = C_M Σ s_j T_j` with
//!   `s = [+, -, -, +, +, -, -, +]`. `s_j = +1` is a rotor turning clockwise
//!   seen from above (its drag pushes the body anticlockwise, `+z`); the two
//!   rotors of a pair counter-rotate and neighbouring upper rotors alternate.
//!
//! The four rows `[f_z, τ_x, τ_y, τ_z]` form the effectiveness matrix `A`
//! (4×8); `allocate` is its minimum-norm pseudo-inverse, so
//! `forward(allocate(w)) = w` for every wrench with `f_x = f_y = 0`. The
//! lateral force the rotors cannot make is reported as a residual, and a
//! solution is flagged infeasible when a rotor would need negative thrust or
//! more than its speed limit.

use nalgebra::{Matrix4, SMatrix, Vector3, Vector4};

use crate::dual::DualVector;

/// Signs of each rotor's reaction torque in the yaw row (eq. 22); `+1` is a
/// rotor turning clockwise seen from above.
pub const YAW_SIGN: [f64; 8] = [1.0, -1.0, -1.0, 1.0, 1.0, -1.0, -1.0, 1.0];

/// Number of rotors.
pub const ROTORS: usize = 8;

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

impl RotorParams {
    /// Where rotor `j` (0-based) sits in the body frame [m]: its axis's place
    /// in the X, at the height of the hub (the model has no coaxial spacing).
    #[must_use]
    pub fn rotor_position(&self, j: usize) -> Vector3<f64> {
        let axis = (j / 2) as f64;
        let angle = core::f64::consts::FRAC_PI_4 + axis * core::f64::consts::FRAC_PI_2;
        Vector3::new(
            self.arm_length_m * crate::math::cos(angle),
            self.arm_length_m * crate::math::sin(angle),
            0.0,
        )
    }

    /// Thrust of one rotor at full command, `k_f Ω_max²` [N].
    #[must_use]
    pub fn max_thrust_n(&self) -> f64 {
        self.thrust_coefficient * self.max_speed_radps * self.max_speed_radps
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

/// The geometry of [`RotorParams`]: its effectiveness matrix and that
/// matrix's pseudo-inverse, both computed once.
#[derive(Clone, Copy, Debug)]
pub struct RotorModel {
    params: RotorParams,
    /// Maps the eight rotor thrusts to `[f_z, τ_x, τ_y, τ_z]`.
    effectiveness: SMatrix<f64, 4, 8>,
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
        let mut a = SMatrix::<f64, 4, 8>::zeros();
        for j in 0..ROTORS {
            let r = params.rotor_position(j);
            a[(0, j)] = 1.0;
            a[(1, j)] = r.y;
            a[(2, j)] = -r.x;
            a[(3, j)] = params.moment_coefficient_m * YAW_SIGN[j];
        }
        let gram: Matrix4<f64> = a * a.transpose();
        let pseudo_inverse = a.transpose() * gram.try_inverse()?;
        Some(Self {
            params,
            effectiveness: a,
            pseudo_inverse,
        })
    }

    /// The parameters.
    #[must_use]
    pub fn params(&self) -> &RotorParams {
        &self.params
    }

    /// The body wrench `f + ε τ` of the eight rotor thrusts [N].
    #[must_use]
    pub fn forward(&self, thrust: &[f64; ROTORS]) -> DualVector {
        let t = SMatrix::<f64, 8, 1>::from_column_slice(thrust);
        let w = self.effectiveness * t;
        DualVector::new(Vector3::new(0.0, 0.0, w[0]), Vector3::new(w[1], w[2], w[3]))
    }

    /// The minimum-norm rotor thrusts for the body wrench `w`; `f_x`, `f_y`
    /// are ignored (they cannot be made) [N].
    #[must_use]
    pub fn inverse(&self, w: &DualVector) -> [f64; ROTORS] {
        let target = Vector4::new(w.re.z, w.du.x, w.du.y, w.du.z);
        let t = self.pseudo_inverse * target;
        let mut thrust = [0.0; ROTORS];
        thrust.copy_from_slice(t.as_slice());
        thrust
    }

    /// Rotor thrusts and speeds for the body wrench `w = f + ε τ`.
    #[must_use]
    pub fn allocate(&self, w: &DualVector) -> RotorReport {
        let thrust = self.inverse(w);
        let mut rotor_speed = [0.0; ROTORS];
        let mut axis_thrust = [0.0; 4];
        let mut feasible = true;
        for (j, &t) in thrust.iter().enumerate() {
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
    fn the_arms_form_the_x_of_d21() {
        let p = RotorParams::default();
        let d = p.arm_length_m / core::f64::consts::SQRT_2;
        let expected = [(d, d), (-d, d), (-d, -d), (d, -d)];
        for (axis, (x, y)) in expected.into_iter().enumerate() {
            for j in [2 * axis, 2 * axis + 1] {
                let r = p.rotor_position(j);
                assert!(
                    (r.x - x).abs() < 1e-15 && (r.y - y).abs() < 1e-15,
                    "{j}: {r}"
                );
                assert!((r.norm() - 0.225).abs() < 1e-15);
            }
        }
    }

    #[test]
    fn one_axis_alone_rolls_and_pitches_as_the_x_says() {
        // 1 N on the front-left pair lifts the left side (τx = y T > 0) and
        // the nose (τy = -x T < 0: a positive τy about body y, which points
        // left, would lower it).
        let m = model();
        let mut t = [0.0; ROTORS];
        t[0] = 0.5;
        t[1] = 0.5;
        let w = m.forward(&t);
        let d = 0.225 / core::f64::consts::SQRT_2;
        assert!((w.re.z - 1.0).abs() < 1e-15);
        assert!((w.du.x - d).abs() < 1e-15);
        assert!((w.du.y + d).abs() < 1e-15);
        assert!(w.du.z.abs() < 1e-15, "a counter-rotating pair makes no yaw");
    }

    #[test]
    fn the_upper_rotors_alternate_and_each_pair_counter_rotates() {
        for axis in 0..4 {
            assert_eq!(YAW_SIGN[2 * axis], -YAW_SIGN[2 * axis + 1]);
            assert_eq!(YAW_SIGN[2 * axis], -YAW_SIGN[(2 * axis + 2) % ROTORS]);
        }
    }

    #[test]
    fn allocation_reproduces_the_wrench_it_can_make() {
        let m = model();
        let w = DualVector::new(Vector3::new(3.0, -2.0, 14.0), Vector3::new(0.1, -0.2, 0.05));
        let r = m.allocate(&w);
        let back = m.forward(&m.inverse(&w));
        assert!((back.re.z - 14.0).abs() < 1e-12);
        assert!((back.du - w.du).norm() < 1e-12);
        assert!((r.axis_thrust.iter().sum::<f64>() - 14.0).abs() < 1e-12);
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
