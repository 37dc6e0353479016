//! Scalar float functions for the pure crates.
//!
//! With `std` (the default) these are the platform's (`f64` methods, which
//! the compiler lowers to hardware instructions or the system libm); without
//! `std` they are the `libm` crate's. One place decides, so the model, the
//! noise and the control laws always use the same functions in one build,
//! and a `no_std` build differs from a `std` one only here.

#[cfg(feature = "std")]
mod imp {
    /// Square root.
    #[inline]
    pub fn sqrt(x: f64) -> f64 {
        x.sqrt()
    }
    /// `(sin x, cos x)`.
    #[inline]
    pub fn sin_cos(x: f64) -> (f64, f64) {
        x.sin_cos()
    }
    /// Tangent.
    #[inline]
    pub fn tan(x: f64) -> f64 {
        x.tan()
    }
    /// Natural logarithm.
    #[inline]
    pub fn ln(x: f64) -> f64 {
        x.ln()
    }
    /// `e^x`.
    #[inline]
    pub fn exp(x: f64) -> f64 {
        x.exp()
    }
    /// `x^y`.
    #[inline]
    pub fn pow(x: f64, y: f64) -> f64 {
        x.powf(y)
    }
    /// Hyperbolic tangent.
    #[inline]
    pub fn tanh(x: f64) -> f64 {
        x.tanh()
    }
    /// Hyperbolic cosine.
    #[inline]
    pub fn cosh(x: f64) -> f64 {
        x.cosh()
    }
    /// Largest integer not above x.
    #[inline]
    pub fn floor(x: f64) -> f64 {
        x.floor()
    }
}

#[cfg(not(feature = "std"))]
mod imp {
    /// Square root.
    #[inline]
    pub fn sqrt(x: f64) -> f64 {
        libm::sqrt(x)
    }
    /// `(sin x, cos x)`.
    #[inline]
    pub fn sin_cos(x: f64) -> (f64, f64) {
        libm::sincos(x)
    }
    /// Tangent.
    #[inline]
    pub fn tan(x: f64) -> f64 {
        libm::tan(x)
    }
    /// Natural logarithm.
    #[inline]
    pub fn ln(x: f64) -> f64 {
        libm::log(x)
    }
    /// `e^x`.
    #[inline]
    pub fn exp(x: f64) -> f64 {
        libm::exp(x)
    }
    /// `x^y`.
    #[inline]
    pub fn pow(x: f64, y: f64) -> f64 {
        libm::pow(x, y)
    }
    /// Hyperbolic tangent.
    #[inline]
    pub fn tanh(x: f64) -> f64 {
        libm::tanh(x)
    }
    /// Hyperbolic cosine.
    #[inline]
    pub fn cosh(x: f64) -> f64 {
        libm::cosh(x)
    }
    /// Largest integer not above x.
    #[inline]
    pub fn floor(x: f64) -> f64 {
        libm::floor(x)
    }
}

pub use imp::{cosh, exp, floor, ln, pow, sin_cos, sqrt, tan, tanh};

/// `sin x`.
#[inline]
#[must_use]
pub fn sin(x: f64) -> f64 {
    sin_cos(x).0
}

/// `cos x`.
#[inline]
#[must_use]
pub fn cos(x: f64) -> f64 {
    sin_cos(x).1
}
