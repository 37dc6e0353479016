//! Twistors: six numbers for a pose, `Γ = p + ε b` (eqs. 6-15).
//!
//! Owns the twistor type, its conversions to and from unit dual quaternions
//! and (attitude, position) pairs, the shadow switch (eqs. 10-12, MATH.md D4,
//! D4b), the kinematics of eq. 15 in closed form (D5), and the error vector
//! `e = ((1-Γ²)⁻¹Γ)_v` with its rate (D7). The real part `p` is the modified
//! Rodrigues parameter vector of the attitude; the dual part is
//! `b = ¼ B(p) r^A = Π(p) r^O` (D3, which corrects the transposes of eq. 8).
//!
//! Closed forms only: nothing here builds dual-quaternion products on the hot
//! path. The tests hold each closed form against the literal product.

use nalgebra::{Quaternion, Vector3};

use crate::dual::DualVector;
use crate::dual_quaternion::{vector_part, DualQuaternion};

/// `B(p) x = (1-|p|²) x + 2 p×x + 2 p (p·x)`, the MRP kinematics matrix.
#[inline]
#[must_use]
pub fn b_times(p: &Vector3<f64>, x: &Vector3<f64>) -> Vector3<f64> {
    (1.0 - p.norm_squared()) * x + 2.0 * p.cross(x) + 2.0 * p.dot(x) * p
}

/// `B(p)^T x = (1-|p|²) x - 2 p×x + 2 p (p·x)`.
#[inline]
#[must_use]
pub fn b_transpose_times(p: &Vector3<f64>, x: &Vector3<f64>) -> Vector3<f64> {
    (1.0 - p.norm_squared()) * x - 2.0 * p.cross(x) + 2.0 * p.dot(x) * p
}

/// The unit quaternion of an MRP vector:
/// `[(1-|p|²), 2p] / (1+|p|²)`. For `|p| > 1` the scalar part is negative.
#[inline]
#[must_use]
pub fn quaternion_from_mrp(p: &Vector3<f64>) -> Quaternion<f64> {
    let n2 = p.norm_squared();
    let k = 1.0 / (1.0 + n2);
    Quaternion::new((1.0 - n2) * k, 2.0 * k * p.x, 2.0 * k * p.y, 2.0 * k * p.z)
}

/// The MRP vector of a unit quaternion, taken in the hemisphere `q_0 >= 0`
/// (MATH.md D4b: never divide by `1 + q_0` when `q_0 < 0`), so `|p| <= 1`.
#[inline]
#[must_use]
pub fn mrp_from_quaternion(q: &Quaternion<f64>) -> Vector3<f64> {
    let q = if q.w < 0.0 { -q } else { *q };
    vector_part(&q) / (1.0 + q.w)
}

/// A twistor `Γ = p + ε b`.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Twistor {
    /// Real part: the modified Rodrigues parameters of the attitude [-].
    pub p: Vector3<f64>,
    /// Dual part: `¼ B(p) r^A` [m], with `r^A` the position in the moving frame.
    pub b: Vector3<f64>,
}

impl Twistor {
    /// `p + ε b`.
    #[inline]
    #[must_use]
    pub const fn new(p: Vector3<f64>, b: Vector3<f64>) -> Self {
        Self { p, b }
    }

    /// The identity pose.
    #[inline]
    #[must_use]
    pub fn identity() -> Self {
        Self::new(Vector3::zeros(), Vector3::zeros())
    }

    /// From the MRP `p` of the attitude and the position `r^A` [m] in the
    /// moving frame A (D3: `b = ¼ B(p) r^A`).
    #[inline]
    #[must_use]
    pub fn from_mrp_position(p: &Vector3<f64>, r_a: &Vector3<f64>) -> Self {
        Self::new(*p, 0.25 * b_times(p, r_a))
    }

    /// From a unit attitude quaternion `q_{A/O}` and the position `r^A` [m] in
    /// the moving frame. Always returns the twistor with `|p| <= 1`.
    #[inline]
    #[must_use]
    pub fn from_attitude_position(q: &Quaternion<f64>, r_a: &Vector3<f64>) -> Self {
        Self::from_mrp_position(&mrp_from_quaternion(q), r_a)
    }

    /// From a unit dual quaternion. `qh` and `-qh` give the same result, the
    /// twistor with `|p| <= 1` (for `q_0 < 0` that is the shadow of the
    /// literal eq. 6, D4b).
    #[inline]
    #[must_use]
    pub fn from_dual_quaternion(qh: &DualQuaternion) -> Self {
        Self::from_attitude_position(&qh.re, &qh.position_inner())
    }

    /// The attitude quaternion (scalar part negative when `|p| > 1`).
    #[inline]
    #[must_use]
    pub fn attitude(&self) -> Quaternion<f64> {
        quaternion_from_mrp(&self.p)
    }

    /// Position in the moving frame A: `r^A = 4 B(p)^T b / (1+|p|²)²` [m].
    #[inline]
    #[must_use]
    pub fn position_inner(&self) -> Vector3<f64> {
        let k = 1.0 + self.p.norm_squared();
        4.0 * b_transpose_times(&self.p, &self.b) / (k * k)
    }

    /// Position in the reference frame O: `r^O = 4 B(p) b / (1+|p|²)²` [m].
    #[inline]
    #[must_use]
    pub fn position_outer(&self) -> Vector3<f64> {
        let k = 1.0 + self.p.norm_squared();
        4.0 * b_times(&self.p, &self.b) / (k * k)
    }

    /// The unit dual quaternion `qh` with `Γ(qh) = self` (eq. 13 guarantees the
    /// unit norm for any twistor).
    #[inline]
    #[must_use]
    pub fn to_dual_quaternion(&self) -> DualQuaternion {
        DualQuaternion::from_pose(&self.attitude(), &self.position_inner())
    }

    /// The shadow twistor `Γ⁻¹`, the same pose seen from `-qh` (eq. 12, D4):
    /// `p_s = -p/|p|²`, `b_s = (2(p·b)p - |p|² b)/|p|⁴`. `None` at `p = 0`,
    /// where no shadow exists.
    #[inline]
    #[must_use]
    pub fn try_shadow(&self) -> Option<Self> {
        let n2 = self.p.norm_squared();
        if n2 == 0.0 {
            return None;
        }
        let p_s = -self.p / n2;
        let b_s = (2.0 * self.p.dot(&self.b) * self.p - n2 * self.b) / (n2 * n2);
        Some(Self::new(p_s, b_s))
    }

    /// True when the shadow switch applies: strictly `|p|² > 1` (D4).
    #[inline]
    #[must_use]
    pub fn needs_shadow(&self) -> bool {
        self.p.norm_squared() > 1.0
    }

    /// The same pose with `|p| <= 1`: the shadow when [`Self::needs_shadow`].
    #[inline]
    #[must_use]
    pub fn canonical(&self) -> Self {
        if self.needs_shadow() {
            // |p| > 1 so the shadow exists.
            self.try_shadow().unwrap_or(*self)
        } else {
            *self
        }
    }

    /// The kinematics of eq. 15, `Γ̇ = ¼(1+Γ) V (1-Γ)`, in closed form (D5),
    /// for the velocity `V = ω + ε v` of the moving frame in its own axes
    /// (rad/s, m/s):
    ///
    /// `ṗ = ¼ B(p) ω`,
    /// `ḃ = ¼ [B(p) v + 2 b×ω - 2(p·b) ω + 2(p·ω) b + 2(b·ω) p]`.
    ///
    /// Evaluated grouped: both `B(p)` products share `¼(1-|p|²)`, and the
    /// two terms along `p` in `ḃ` (from `B(p) v` and `2(b·ω) p`) and its two
    /// cross products are summed before scaling, about 100 flops in all
    /// against 125 for the terms one by one.
    #[inline]
    #[must_use]
    pub fn rate(&self, v: &DualVector) -> Self {
        let (p, b, w, u) = (&self.p, &self.b, &v.re, &v.du);
        let c = 0.25 * (1.0 - p.norm_squared());
        let half_pw = 0.5 * p.dot(w);
        let p_dot = c * w + 0.5 * p.cross(w) + half_pw * p;
        let b_dot = c * u
            + 0.5 * (p.cross(u) + b.cross(w))
            + (0.5 * (p.dot(u) + b.dot(w))) * p
            + half_pw * b
            - (0.5 * p.dot(b)) * w;
        Self::new(p_dot, b_dot)
    }

    /// The reference frame's `-g ẑ` [m/s²] in the moving frame's axes, for
    /// gravity `g` [m/s²]: `q* (-g ẑ) q` with `q` the attitude, written
    /// straight from `p` (with `s = 1/(1+|p|²)`, `c = 1-|p|²`, the third row
    /// of the rotation matrix is `4s²(2 p_x p_z - c p_y, 2 p_y p_z + c p_x)`
    /// and `1 - 8s²(p_x² + p_y²)`), so no quaternion is built for it.
    #[inline]
    #[must_use]
    pub fn gravity_in_body(&self, g: f64) -> Vector3<f64> {
        let p = &self.p;
        let n2 = p.norm_squared();
        let c = 1.0 - n2;
        let s = 1.0 / (1.0 + n2);
        let k = 4.0 * s * s;
        -g * Vector3::new(
            k * (2.0 * p.x * p.z - c * p.y),
            k * (2.0 * p.y * p.z + c * p.x),
            1.0 - 2.0 * k * (p.x * p.x + p.y * p.y),
        )
    }

    /// The error vector `e = ((1-Γ²)⁻¹ Γ)_v = ½ (qh)_v` (D7):
    /// `e_r = p/(1+|p|²)`, `e_d = b/(1+|p|²) - 2(p·b) p/(1+|p|²)²`.
    #[inline]
    #[must_use]
    pub fn error_vector(&self) -> DualVector {
        let k = 1.0 / (1.0 + self.p.norm_squared());
        DualVector::new(
            self.p * k,
            self.b * k - 2.0 * self.p.dot(&self.b) * k * k * self.p,
        )
    }

    /// The rate of the error vector along the velocity `V` (same frame as
    /// [`Self::rate`]): `ė = ¼ (qh V)_v` (D7).
    #[inline]
    #[must_use]
    pub fn error_vector_rate(&self, v: &DualVector) -> DualVector {
        let q = self.attitude();
        let qv = vector_part(&q);
        // Dual part of qh: d = ½ q r^A, written out for a pure r^A.
        let r = self.position_inner();
        let d0 = -0.5 * qv.dot(&r);
        let dv = 0.5 * (q.w * r + qv.cross(&r));
        DualVector::new(
            0.25 * (q.w * v.re + qv.cross(&v.re)),
            0.25 * (q.w * v.du + qv.cross(&v.du) + d0 * v.re + dv.cross(&v.re)),
        )
    }

    /// `self + k·rate`, the update an integrator stage makes.
    #[inline]
    #[must_use]
    pub fn add_scaled(&self, rate: &Self, k: f64) -> Self {
        Self::new(self.p + rate.p * k, self.b + rate.b * k)
    }

    /// The six components `[p, b]`.
    #[inline]
    #[must_use]
    pub fn to_array(&self) -> [f64; 6] {
        [self.p.x, self.p.y, self.p.z, self.b.x, self.b.y, self.b.z]
    }

    /// True when all six components are finite.
    #[inline]
    #[must_use]
    pub fn is_finite(&self) -> bool {
        self.p.iter().chain(self.b.iter()).all(|x| x.is_finite())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dual_quaternion::from_rotation_vector;

    #[test]
    fn identity_maps_to_the_identity_pose() {
        let qh = Twistor::identity().to_dual_quaternion();
        assert_eq!(qh, DualQuaternion::identity());
    }

    #[test]
    fn mrp_of_a_negative_hemisphere_quaternion_is_finite() {
        // D4b: q ≈ -1 is a tiny rotation; p = q_v/(1+q_0) would be 0/0.
        let q = Quaternion::new(-1.0, 0.0, 0.0, 0.0);
        assert_eq!(mrp_from_quaternion(&q), Vector3::zeros());
        let q = -from_rotation_vector(&Vector3::new(1e-9, 0.0, 0.0));
        let p = mrp_from_quaternion(&q);
        assert!(p.iter().all(|x| x.is_finite()) && p.norm() < 1e-9);
    }

    #[test]
    fn shadow_of_shadow_is_the_original() {
        let g = Twistor::new(Vector3::new(0.9, -0.8, 0.3), Vector3::new(1.0, 2.0, -3.0));
        let back = g
            .try_shadow()
            .and_then(|s| s.try_shadow())
            .expect("p is non-zero");
        assert!((back.p - g.p).norm() < 1e-15 && (back.b - g.b).norm() < 1e-14);
        assert!(Twistor::identity().try_shadow().is_none());
    }

    #[test]
    fn switch_is_strict_at_unit_norm() {
        let g = Twistor::new(Vector3::new(1.0, 0.0, 0.0), Vector3::zeros());
        assert!(!g.needs_shadow());
        assert_eq!(g.canonical(), g);
    }
}
