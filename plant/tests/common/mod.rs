//! Residual measures shared by the plant's algebra and kinematics tests,
//! and the switch that prints each residual beside its tolerance.
#![allow(dead_code)] // each test binary uses its own subset

use plant::nalgebra::Matrix3;
use plant::twistor::Twistor;

/// Largest absolute value, NaN-propagating (a NaN residual must fail).
pub fn max_abs(xs: impl IntoIterator<Item = f64>) -> f64 {
    xs.into_iter()
        .map(f64::abs)
        .fold(0.0, |m, d| if d.is_nan() || d > m { d } else { m })
}

pub fn tw_dist(a: &Twistor, b: &Twistor) -> f64 {
    max_abs(a.to_array().iter().zip(b.to_array()).map(|(x, y)| x - y))
}

pub fn m_dist(a: &Matrix3<f64>, b: &Matrix3<f64>) -> f64 {
    max_abs((a - b).iter().copied())
}

/// Prints `residual` beside `tol` when `PLANT_TEST_RESIDUALS` is set.
pub fn report(label: &str, residual: f64, tol: f64) {
    if std::env::var_os("PLANT_TEST_RESIDUALS").is_some() {
        eprintln!("RESIDUAL {label} {residual:e} {tol:e}");
    }
}
