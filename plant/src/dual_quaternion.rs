//! Quaternions and dual quaternions in the project's convention (MATH.md D1, D2).
//!
//! Owns the Hamilton product on `[w, x, y, z]` quaternions (nalgebra's
//! [`Quaternion`], built with `Quaternion::new(w, x, y, z)`) and a dual
//! quaternion type written here, so that nalgebra's own `DualQuaternion` can be
//! an independent cross-check in the tests.
//!
//! Conventions: `q = q_{A/O}` maps A-frame components to O-frame components,
//! `x^O = q x^A q*`. A pose is `qh = q + ε ½ q r^A = q + ε ½ r^O q`.

use core::ops::{Add, Mul, Neg, Sub};

use nalgebra::{Matrix3, Quaternion, Vector3};

use crate::dual::DualVector;

/// The pure quaternion `[0, v]` of eq. 3.
#[inline]
#[must_use]
pub fn pure(v: &Vector3<f64>) -> Quaternion<f64> {
    Quaternion::new(0.0, v.x, v.y, v.z)
}

/// The vector part `(q)_v` of eq. 2.
#[inline]
#[must_use]
pub fn vector_part(q: &Quaternion<f64>) -> Vector3<f64> {
    Vector3::new(q.i, q.j, q.k)
}

/// `q v q*` for a unit quaternion `q_{A/O}`: A-frame components to O-frame.
#[inline]
#[must_use]
pub fn rotate(q: &Quaternion<f64>, v: &Vector3<f64>) -> Vector3<f64> {
    let u = vector_part(q);
    let t = 2.0 * u.cross(v);
    v + q.w * t + u.cross(&t)
}

/// `q* v q` for a unit quaternion `q_{A/O}`: O-frame components to A-frame.
#[inline]
#[must_use]
pub fn rotate_inverse(q: &Quaternion<f64>, v: &Vector3<f64>) -> Vector3<f64> {
    let u = -vector_part(q);
    let t = 2.0 * u.cross(v);
    v + q.w * t + u.cross(&t)
}

/// The rotation matrix `R` of a unit quaternion, with `x^O = R x^A`.
#[must_use]
pub fn rotation_matrix(q: &Quaternion<f64>) -> Matrix3<f64> {
    let (w, x, y, z) = (q.w, q.i, q.j, q.k);
    Matrix3::new(
        1.0 - 2.0 * (y * y + z * z),
        2.0 * (x * y - w * z),
        2.0 * (x * z + w * y),
        2.0 * (x * y + w * z),
        1.0 - 2.0 * (x * x + z * z),
        2.0 * (y * z - w * x),
        2.0 * (x * z - w * y),
        2.0 * (y * z + w * x),
        1.0 - 2.0 * (x * x + y * y),
    )
}

/// The unit quaternion of a rotation vector `θ n` (axis times angle, rad):
/// `[cos(θ/2), sin(θ/2) n]`.
#[must_use]
pub fn from_rotation_vector(v: &Vector3<f64>) -> Quaternion<f64> {
    let angle = v.norm();
    if angle < 1e-12 {
        // Second-order series: exact to rounding for the angles noise produces.
        let h = 0.5 * v;
        return Quaternion::new(1.0 - 0.125 * angle * angle, h.x, h.y, h.z);
    }
    let (s, c) = crate::math::sin_cos(0.5 * angle);
    let n = v * (s / angle);
    Quaternion::new(c, n.x, n.y, n.z)
}

/// A dual quaternion `re + ε du` (eq. 1), not necessarily of unit norm.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DualQuaternion {
    /// Real part. For a pose, the attitude quaternion `q_{A/O}`.
    pub re: Quaternion<f64>,
    /// Dual part. For a pose, `½ q r^A`.
    pub du: Quaternion<f64>,
}

impl DualQuaternion {
    /// `re + ε du`.
    #[inline]
    #[must_use]
    pub const fn new(re: Quaternion<f64>, du: Quaternion<f64>) -> Self {
        Self { re, du }
    }

    /// The identity pose, `1 + ε 0`.
    #[inline]
    #[must_use]
    pub fn identity() -> Self {
        Self::new(Quaternion::identity(), Quaternion::new(0.0, 0.0, 0.0, 0.0))
    }

    /// The real scalar `k` as a dual quaternion.
    #[inline]
    #[must_use]
    pub fn scalar(k: f64) -> Self {
        Self::new(
            Quaternion::new(k, 0.0, 0.0, 0.0),
            Quaternion::new(0.0, 0.0, 0.0, 0.0),
        )
    }

    /// The pose `q + ε ½ q r^A` of a unit attitude `q = q_{A/O}` and a
    /// position `r^A` [m] in the A frame (MATH.md D2).
    #[inline]
    #[must_use]
    pub fn from_pose(q: &Quaternion<f64>, r_a: &Vector3<f64>) -> Self {
        Self::new(*q, (q * pure(r_a)) * 0.5)
    }

    /// The pose `q + ε ½ r^O q` from a position `r^O` [m] in the O frame.
    #[inline]
    #[must_use]
    pub fn from_pose_outer(q: &Quaternion<f64>, r_o: &Vector3<f64>) -> Self {
        Self::new(*q, (pure(r_o) * q) * 0.5)
    }

    /// Position `r^A = 2 (q* q_d)_v` of a unit pose, in the A frame [m].
    #[inline]
    #[must_use]
    pub fn position_inner(&self) -> Vector3<f64> {
        2.0 * vector_part(&(self.re.conjugate() * self.du))
    }

    /// Position `r^O = 2 (q_d q*)_v` of a unit pose, in the O frame [m].
    #[inline]
    #[must_use]
    pub fn position_outer(&self) -> Vector3<f64> {
        2.0 * vector_part(&(self.du * self.re.conjugate()))
    }

    /// The pure dual quaternion of a dual vector: `[0, re] + ε [0, du]`.
    #[inline]
    #[must_use]
    pub fn from_dual_vector(v: &DualVector) -> Self {
        Self::new(pure(&v.re), pure(&v.du))
    }

    /// The vector part `(qh)_v`, as a dual vector.
    #[inline]
    #[must_use]
    pub fn vector(&self) -> DualVector {
        DualVector::new(vector_part(&self.re), vector_part(&self.du))
    }

    /// The conjugate `q_r* + ε q_d*`.
    #[inline]
    #[must_use]
    pub fn conjugate(&self) -> Self {
        Self::new(self.re.conjugate(), self.du.conjugate())
    }

    /// Inverse `a⁻¹ − ε a⁻¹ b a⁻¹`; `None` when the real part is zero.
    #[must_use]
    pub fn try_inverse(&self) -> Option<Self> {
        let n2 = self.re.norm_squared();
        if n2 == 0.0 {
            return None;
        }
        let a_inv = self.re.conjugate() / n2;
        Some(Self::new(a_inv, -(a_inv * self.du * a_inv)))
    }

    /// Multiplies both parts by a real number.
    #[inline]
    #[must_use]
    pub fn scale(&self, k: f64) -> Self {
        Self::new(self.re * k, self.du * k)
    }

    /// The eight components `[re.w, re.x, re.y, re.z, du.w, du.x, du.y, du.z]`.
    #[must_use]
    pub fn to_array(&self) -> [f64; 8] {
        [
            self.re.w, self.re.i, self.re.j, self.re.k, self.du.w, self.du.i, self.du.j, self.du.k,
        ]
    }
}

impl Mul for DualQuaternion {
    type Output = Self;
    /// Eq. 1: `(p_r + ε p_d)(q_r + ε q_d) = p_r q_r + ε (p_r q_d + p_d q_r)`.
    #[inline]
    fn mul(self, o: Self) -> Self {
        Self::new(self.re * o.re, self.re * o.du + self.du * o.re)
    }
}

impl Add for DualQuaternion {
    type Output = Self;
    #[inline]
    fn add(self, o: Self) -> Self {
        Self::new(self.re + o.re, self.du + o.du)
    }
}

impl Sub for DualQuaternion {
    type Output = Self;
    #[inline]
    fn sub(self, o: Self) -> Self {
        Self::new(self.re - o.re, self.du - o.du)
    }
}

impl Neg for DualQuaternion {
    type Output = Self;
    #[inline]
    fn neg(self) -> Self {
        Self::new(-self.re, -self.du)
    }
}

/// The frame change `qh* X qh` of a dual vector, in closed form: for a unit
/// pose `qh_{A/O}` and `X` in O components, the result is in A components,
/// `R^T x_r + ε (R^T x_d + (R^T x_r) × r^A)` (MATH.md D6).
#[inline]
#[must_use]
pub fn transform_to_inner(q: &Quaternion<f64>, r_a: &Vector3<f64>, x: &DualVector) -> DualVector {
    let re = rotate_inverse(q, &x.re);
    DualVector::new(re, rotate_inverse(q, &x.du) + re.cross(r_a))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotate_matches_the_sandwich_product() {
        let q = from_rotation_vector(&Vector3::new(0.3, -1.2, 0.7));
        let v = Vector3::new(1.0, 2.0, -0.5);
        let sandwich = vector_part(&(q * pure(&v) * q.conjugate()));
        assert!((rotate(&q, &v) - sandwich).norm() < 1e-15);
        assert!((rotation_matrix(&q) * v - sandwich).norm() < 1e-15);
        assert!((rotate_inverse(&q, &rotate(&q, &v)) - v).norm() < 1e-15);
    }

    #[test]
    fn pose_positions_round_trip() {
        let q = from_rotation_vector(&Vector3::new(-0.4, 0.2, 2.9));
        let r_a = Vector3::new(0.5, -3.0, 1.25);
        let qh = DualQuaternion::from_pose(&q, &r_a);
        assert!((qh.position_inner() - r_a).norm() < 1e-15);
        let r_o = rotate(&q, &r_a);
        assert!((qh.position_outer() - r_o).norm() < 1e-14);
        let qh_outer = DualQuaternion::from_pose_outer(&q, &r_o);
        let d = qh - qh_outer;
        assert!(d.to_array().iter().all(|x| x.abs() < 1e-15));
    }

    #[test]
    fn inverse_of_a_unit_pose_is_its_conjugate() {
        let q = from_rotation_vector(&Vector3::new(1.0, 0.5, -0.25));
        let qh = DualQuaternion::from_pose(&q, &Vector3::new(1.0, 2.0, 3.0));
        let inv = qh.try_inverse().expect("unit pose");
        let d = inv - qh.conjugate();
        assert!(d.to_array().iter().all(|x| x.abs() < 1e-15));
    }
}
