//! Dual numbers and dual vectors.
//!
//! Owns the arithmetic of `a + ε b` with `ε² = 0`, for scalars ([`Dual`]) and
//! for 3-vectors ([`DualVector`]). A dual vector carries a rigid-body velocity
//! (`ω + ε v`) or a wrench (`f + ε τ`) in the paper's convention. Nothing here
//! knows about frames; callers say which frame a vector is in.

use core::ops::{Add, AddAssign, Mul, Neg, Sub};

use nalgebra::Vector3;

/// A dual number `re + ε du`.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Dual {
    /// Real part.
    pub re: f64,
    /// Dual part (the coefficient of ε).
    pub du: f64,
}

impl Dual {
    /// `re + ε du`.
    #[inline]
    #[must_use]
    pub const fn new(re: f64, du: f64) -> Self {
        Self { re, du }
    }

    /// Dual-number extension of a smooth function: `f(a + εb) = f(a) + ε b f'(a)`.
    #[inline]
    #[must_use]
    pub fn map(self, f: impl Fn(f64) -> f64, df: impl Fn(f64) -> f64) -> Self {
        Self::new(f(self.re), self.du * df(self.re))
    }

    /// `tan` of a dual number.
    #[inline]
    #[must_use]
    pub fn tan(self) -> Self {
        let t = crate::math::tan(self.re);
        Self::new(t, self.du * (1.0 + t * t))
    }

    /// `sin` of a dual number.
    #[inline]
    #[must_use]
    pub fn sin(self) -> Self {
        let (s, c) = crate::math::sin_cos(self.re);
        Self::new(s, self.du * c)
    }

    /// `cos` of a dual number.
    #[inline]
    #[must_use]
    pub fn cos(self) -> Self {
        let (s, c) = crate::math::sin_cos(self.re);
        Self::new(c, -self.du * s)
    }

    /// Multiplicative inverse; `None` when the real part is zero (pure dual
    /// numbers have no inverse).
    #[inline]
    #[must_use]
    pub fn try_inverse(self) -> Option<Self> {
        if self.re == 0.0 {
            None
        } else {
            let inv = 1.0 / self.re;
            Some(Self::new(inv, -self.du * inv * inv))
        }
    }
}

impl Add for Dual {
    type Output = Self;
    #[inline]
    fn add(self, o: Self) -> Self {
        Self::new(self.re + o.re, self.du + o.du)
    }
}

impl Sub for Dual {
    type Output = Self;
    #[inline]
    fn sub(self, o: Self) -> Self {
        Self::new(self.re - o.re, self.du - o.du)
    }
}

impl Mul for Dual {
    type Output = Self;
    #[inline]
    fn mul(self, o: Self) -> Self {
        Self::new(self.re * o.re, self.re * o.du + self.du * o.re)
    }
}

impl Neg for Dual {
    type Output = Self;
    #[inline]
    fn neg(self) -> Self {
        Self::new(-self.re, -self.du)
    }
}

/// A dual vector `re + ε du` of two 3-vectors.
///
/// As a velocity it is `ω + ε v` (angular then linear, rad/s and m/s); as a
/// wrench `f + ε τ` (force then torque, N and N·m), both in the frame the
/// owner documents.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DualVector {
    /// Real part: angular velocity, or force.
    pub re: Vector3<f64>,
    /// Dual part: linear velocity, or torque.
    pub du: Vector3<f64>,
}

impl Default for DualVector {
    fn default() -> Self {
        Self::zero()
    }
}

impl DualVector {
    /// `re + ε du`.
    #[inline]
    #[must_use]
    pub const fn new(re: Vector3<f64>, du: Vector3<f64>) -> Self {
        Self { re, du }
    }

    /// The zero dual vector.
    #[inline]
    #[must_use]
    pub fn zero() -> Self {
        Self::new(Vector3::zeros(), Vector3::zeros())
    }

    /// The six components `[re, du]`.
    #[inline]
    #[must_use]
    pub fn to_array(&self) -> [f64; 6] {
        [
            self.re.x, self.re.y, self.re.z, self.du.x, self.du.y, self.du.z,
        ]
    }

    /// From six components `[re, du]`.
    #[inline]
    #[must_use]
    pub fn from_array(a: [f64; 6]) -> Self {
        Self::new(
            Vector3::new(a[0], a[1], a[2]),
            Vector3::new(a[3], a[4], a[5]),
        )
    }

    /// Applies `f` to each of the six real components (the elementwise reading
    /// of MATH.md D11).
    #[inline]
    #[must_use]
    pub fn map(&self, f: impl Fn(f64) -> f64) -> Self {
        Self::new(self.re.map(&f), self.du.map(&f))
    }

    /// Componentwise product with another dual vector's components.
    #[inline]
    #[must_use]
    pub fn component_mul(&self, o: &Self) -> Self {
        Self::new(self.re.component_mul(&o.re), self.du.component_mul(&o.du))
    }

    /// Dual cross product: `a_r × b_r + ε (a_r × b_d + a_d × b_r)`.
    #[inline]
    #[must_use]
    pub fn cross(&self, o: &Self) -> Self {
        Self::new(
            self.re.cross(&o.re),
            self.re.cross(&o.du) + self.du.cross(&o.re),
        )
    }

    /// Dual dot product: `a_r·b_r + ε (a_r·b_d + a_d·b_r)`.
    #[inline]
    #[must_use]
    pub fn dot(&self, o: &Self) -> Dual {
        Dual::new(self.re.dot(&o.re), self.re.dot(&o.du) + self.du.dot(&o.re))
    }

    /// Scales both parts by a real number.
    #[inline]
    #[must_use]
    pub fn scale(&self, k: f64) -> Self {
        Self::new(self.re * k, self.du * k)
    }

    /// Multiplies by a dual scalar: `(a + εb)(x + εy) = a x + ε (a y + b x)`.
    #[inline]
    #[must_use]
    pub fn dual_scale(&self, k: Dual) -> Self {
        Self::new(self.re * k.re, self.du * k.re + self.re * k.du)
    }

    /// The swap operator Ê of eq. 30: `Ê(a + εb) = b + εa`.
    #[inline]
    #[must_use]
    pub fn swap(&self) -> Self {
        Self::new(self.du, self.re)
    }

    /// True when all six components are finite.
    #[inline]
    #[must_use]
    pub fn is_finite(&self) -> bool {
        let (r, d) = (&self.re, &self.du);
        [r.x, r.y, r.z, d.x, d.y, d.z].iter().all(|x| x.is_finite())
    }
}

impl Add for DualVector {
    type Output = Self;
    #[inline]
    fn add(self, o: Self) -> Self {
        Self::new(self.re + o.re, self.du + o.du)
    }
}

impl AddAssign for DualVector {
    #[inline]
    fn add_assign(&mut self, o: Self) {
        self.re += o.re;
        self.du += o.du;
    }
}

impl Sub for DualVector {
    type Output = Self;
    #[inline]
    fn sub(self, o: Self) -> Self {
        Self::new(self.re - o.re, self.du - o.du)
    }
}

impl Neg for DualVector {
    type Output = Self;
    #[inline]
    fn neg(self) -> Self {
        Self::new(-self.re, -self.du)
    }
}

impl Mul<f64> for DualVector {
    type Output = Self;
    #[inline]
    fn mul(self, k: f64) -> Self {
        self.scale(k)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn epsilon_squares_to_zero() {
        let e = Dual::new(0.0, 1.0);
        assert_eq!(e * e, Dual::new(0.0, 0.0));
    }

    #[test]
    fn dual_inverse_works() {
        let a = Dual::new(2.0, 3.0);
        let inv = a.try_inverse().expect("real part is non-zero");
        let one = a * inv;
        assert!((one.re - 1.0).abs() < 1e-15 && one.du.abs() < 1e-15);
        assert!(Dual::new(0.0, 1.0).try_inverse().is_none());
    }

    #[test]
    fn dual_functions_carry_the_derivative() {
        let x = Dual::new(0.3, 1.0);
        assert!((x.tan().du - 1.0 / libm::cos(0.3).powi(2)).abs() < 1e-14);
        assert!((x.sin().du - libm::cos(0.3)).abs() < 1e-15);
        assert!((x.cos().du + libm::sin(0.3)).abs() < 1e-15);
    }

    #[test]
    fn swap_is_an_involution() {
        let v = DualVector::from_array([1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        assert_eq!(v.swap().swap(), v);
        assert_eq!(v.swap().to_array(), [4.0, 5.0, 6.0, 1.0, 2.0, 3.0]);
    }
}
