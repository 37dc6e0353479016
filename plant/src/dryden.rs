//! Dryden turbulence in the low-altitude form of MIL-HDBK-1797 (and
//! MIL-F-8785C before it): the gust velocity as white noise through the
//! Dryden filters, with scale lengths and intensities from the altitude and
//! the wind at 6 m (20 ft) (MATH.md D25).
//!
//! Below 1000 ft, with `h` the altitude in feet and `W20` the wind at 20 ft:
//!
//! - scale lengths `L_w = h`, `L_u = L_v = h / (0.177 + 0.000823 h)^1.2`;
//! - intensities `σ_w = 0.1 W20`, `σ_u = σ_v = σ_w / (0.177 + 0.000823 h)^0.4`;
//! - autocorrelations, over a time lag `τ` at airspeed `V` (Taylor's frozen
//!   turbulence: the field is carried past the vehicle), `T = L / V`:
//!   longitudinal `R_u = σ_u² e^{−τ/T}`, lateral and vertical
//!   `R = σ² (1 − τ / 2T) e^{−τ/T}`.
//!
//! `u` is along the mean wind, `w` vertical (positive down in the handbook;
//! here up, which changes no statistic), `v` completing the triad.
//! `u` is an exact first-order autoregression; `v` and `w` are the
//! critically damped second-order filter `(1 + √3 T s) / (1 + T s)²` driven
//! by white noise of intensity `σ² T` (which gives variance `σ²`),
//! integrated in sub-steps of at most `T / 100`. The handbook's severities
//! set `W20`: light 15 kn, moderate 30 kn, severe 45 kn. Pure: the noise
//! comes from a seeded stream of its own.

use crate::measurement::NormalStream;

/// One knot [m/s].
const KNOT_MPS: f64 = 1852.0 / 3600.0;
/// One foot [m].
const FOOT_M: f64 = 0.3048;
/// The low-altitude form holds up to 1000 ft.
const TOP_M: f64 = 1000.0 * FOOT_M;
/// Below 10 ft the scale lengths shrink to nothing; the handbook's own
/// figures start there, and so does this.
const BOTTOM_M: f64 = 10.0 * FOOT_M;
/// Slower than this the frozen field would stand still; the turbulence is
/// then carried at this speed.
pub const MIN_AIRSPEED_MPS: f64 = 0.5;

/// MIL-HDBK-1797's low-altitude turbulence severities.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Severity {
    /// `W20` = 15 kn.
    Light,
    /// `W20` = 30 kn.
    Moderate,
    /// `W20` = 45 kn.
    Severe,
}

impl Severity {
    /// The wind at 6 m that sets the intensities [m/s].
    #[must_use]
    pub fn wind_at_6m_mps(self) -> f64 {
        KNOT_MPS
            * match self {
                Self::Light => 15.0,
                Self::Moderate => 30.0,
                Self::Severe => 45.0,
            }
    }
}

/// Scale lengths and intensities of `u`, `v`, `w`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Scales {
    /// Scale lengths [m].
    pub length_m: [f64; 3],
    /// Standard deviations [m/s].
    pub sigma_mps: [f64; 3],
}

impl Scales {
    /// The low-altitude scales at `altitude_m` (held to 10-1000 ft) for a
    /// wind at 6 m of `w20_mps`.
    #[must_use]
    pub fn low_altitude(altitude_m: f64, w20_mps: f64) -> Self {
        let h_ft = altitude_m.clamp(BOTTOM_M, TOP_M) / FOOT_M;
        let base = 0.177 + 0.000_823 * h_ft;
        let horizontal_ft = h_ft / crate::math::pow(base, 1.2);
        let sigma_w = 0.1 * w20_mps;
        let sigma_h = sigma_w / crate::math::pow(base, 0.4);
        Self {
            length_m: [
                horizontal_ft * FOOT_M,
                horizontal_ft * FOOT_M,
                h_ft * FOOT_M,
            ],
            sigma_mps: [sigma_h, sigma_h, sigma_w],
        }
    }
}

/// The filters' state and their noise.
#[derive(Clone, Debug)]
pub struct Dryden {
    u: f64,
    /// `v` and `w`: the filter's `z` and `dz/dt`.
    lateral: [[f64; 2]; 2],
    normal: NormalStream,
}

impl Dryden {
    /// Still air, the noise seeded by `seed`.
    #[must_use]
    pub fn new(seed: u64) -> Self {
        Self {
            u: 0.0,
            lateral: [[0.0; 2]; 2],
            // A stream of its own: no other noise of the same seed is reused.
            normal: NormalStream::seeded(seed ^ 0xD12D_E000_0000_0003),
        }
    }

    /// The gust `[u, v, w]` [m/s] after `h` seconds more at `airspeed_mps`.
    pub fn step(&mut self, h: f64, airspeed_mps: f64, scales: &Scales) -> [f64; 3] {
        let v = airspeed_mps.max(MIN_AIRSPEED_MPS);
        let t_u = scales.length_m[0] / v;
        let a = crate::math::exp(-h / t_u);
        let sigma_u = scales.sigma_mps[0];
        self.u = a * self.u + sigma_u * crate::math::sqrt(1.0 - a * a) * self.normal.sample();
        let mut out = [self.u, 0.0, 0.0];
        for (i, axis) in [1usize, 2].into_iter().enumerate() {
            let t = scales.length_m[axis] / v;
            out[axis] = self.second_order(i, h, t, scales.sigma_mps[axis]);
        }
        out
    }

    /// Filter `i` (v or w) over `h` with time constant `t` and output
    /// deviation `sigma`; its output.
    fn second_order(&mut self, i: usize, h: f64, t: f64, sigma: f64) -> f64 {
        // At least one sub-step, each at most T / 100.
        let n = crate::math::floor(100.0 * h / t).max(0.0) as u32 + 1;
        let dt = h / f64::from(n);
        // T² z'' + 2 T z' + z = n, n white of intensity q = σ² T, held over
        // a sub-step.
        let noise = crate::math::sqrt(sigma * sigma * t / dt);
        let [z, dz] = &mut self.lateral[i];
        for _ in 0..n {
            let input = noise * self.normal.sample();
            *dz += dt * (input - *z - 2.0 * t * *dz) / (t * t);
            *z += dt * *dz;
        }
        *z + crate::math::sqrt(3.0) * t * *dz
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Variance and autocorrelation at lag `T` of each component over a
    /// long run.
    fn statistics(scales: &Scales, airspeed: f64, h: f64, n: usize) -> [(f64, f64); 3] {
        let mut d = Dryden::new(7);
        let lags: [usize; 3] =
            core::array::from_fn(|i| (scales.length_m[i] / airspeed / h).round() as usize);
        let longest = *lags.iter().max().unwrap_or(&1);
        let mut samples: Vec<[f64; 3]> = Vec::with_capacity(n);
        // Warm-up: start from the stationary state, not from still air.
        for _ in 0..20 * longest {
            d.step(h, airspeed, scales);
        }
        for _ in 0..n {
            samples.push(d.step(h, airspeed, scales));
        }
        core::array::from_fn(|c| {
            let mean = samples.iter().map(|s| s[c]).sum::<f64>() / n as f64;
            let var = samples.iter().map(|s| (s[c] - mean).powi(2)).sum::<f64>() / n as f64;
            let lag = lags[c];
            let cov = samples
                .windows(lag + 1)
                .map(|w| (w[0][c] - mean) * (w[lag][c] - mean))
                .sum::<f64>()
                / (n - lag) as f64;
            (var, cov)
        })
    }

    #[test]
    fn each_component_has_the_dryden_variance_and_autocorrelation() {
        let scales = Scales {
            length_m: [20.0, 20.0, 10.0],
            sigma_mps: [1.5, 1.5, 0.8],
        };
        let airspeed = 10.0;
        let stats = statistics(&scales, airspeed, 0.02, 2_000_000);
        // At lag T: e^-1 for u, (1 - 1/2) e^-1 for v and w.
        let shape = [(-1f64).exp(), 0.5 * (-1f64).exp(), 0.5 * (-1f64).exp()];
        for c in 0..3 {
            let s2 = scales.sigma_mps[c].powi(2);
            let (var, cov) = stats[c];
            assert!(
                (var - s2).abs() < 0.1 * s2,
                "component {c}: variance {var} vs {s2}"
            );
            let want = shape[c] * s2;
            assert!(
                (cov - want).abs() < 0.1 * want,
                "component {c}: R(T) {cov} vs {want}"
            );
        }
    }

    #[test]
    fn the_low_altitude_scales_follow_the_handbook() {
        // At 100 ft in a moderate W20 of 30 kn (15.4 m/s).
        let s = Scales::low_altitude(100.0 * FOOT_M, Severity::Moderate.wind_at_6m_mps());
        let base: f64 = 0.177 + 0.0823;
        assert!((s.length_m[2] - 100.0 * FOOT_M).abs() < 1e-9);
        let l_u = 100.0 / base.powf(1.2) * FOOT_M;
        assert!((s.length_m[0] - l_u).abs() < 1e-9, "{s:?}");
        let sigma_w = 0.1 * 30.0 * KNOT_MPS;
        assert!((s.sigma_mps[2] - sigma_w).abs() < 1e-12);
        assert!((s.sigma_mps[0] - sigma_w / base.powf(0.4)).abs() < 1e-12);
        // Held to the form's range.
        assert_eq!(
            Scales::low_altitude(0.0, 10.0),
            Scales::low_altitude(BOTTOM_M, 10.0)
        );
        assert_eq!(
            Scales::low_altitude(5000.0, 10.0),
            Scales::low_altitude(TOP_M, 10.0)
        );
    }

    #[test]
    fn the_same_seed_gives_the_same_gusts() {
        let s = Scales::low_altitude(5.0, Severity::Light.wind_at_6m_mps());
        let (mut a, mut b) = (Dryden::new(3), Dryden::new(3));
        for _ in 0..1000 {
            assert_eq!(a.step(0.001, 3.0, &s), b.step(0.001, 3.0, &s));
        }
        let mut c = Dryden::new(4);
        assert_ne!(a.step(0.001, 3.0, &s), c.step(0.001, 3.0, &s));
    }
}
