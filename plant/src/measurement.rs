//! What a sensor suite reports of the vehicle, and seeded measurement noise
//! (MATH.md D17).
//!
//! Owns the measured absolute state (the message a flight board receives) and
//! a deterministic noise source: a xoshiro256++ generator seeded through
//! splitmix64, Gaussian samples by Box-Muller. The same seed gives the same
//! noise on every platform; twelve samples are drawn per measurement whatever
//! the levels, so changing a level rescales the noise without reshuffling it.

use nalgebra::{Quaternion, Vector3};

use crate::dual_quaternion::from_rotation_vector;

/// The vehicle's absolute state as measured.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Measurement {
    /// Position of the body origin, inertial frame [m].
    pub position: Vector3<f64>,
    /// Attitude `q_{B/I}` (body to inertial components), unit, `w >= 0`.
    pub attitude: Quaternion<f64>,
    /// Linear velocity `v^B`: inertial velocity in body axes [m/s].
    pub velocity: Vector3<f64>,
    /// Angular velocity `ω^B` of the body w.r.t. inertial, body axes [rad/s].
    pub angular_velocity: Vector3<f64>,
}

impl Measurement {
    /// True when every component is finite.
    #[must_use]
    pub fn is_finite(&self) -> bool {
        self.position
            .iter()
            .chain(self.attitude.coords.iter())
            .chain(self.velocity.iter())
            .chain(self.angular_velocity.iter())
            .all(|x| x.is_finite())
    }
}

/// Standard deviations of the white Gaussian measurement noise (1σ).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NoiseLevels {
    /// Position, additive [m].
    pub position_m: f64,
    /// Attitude, a rotation vector applied on the body side [rad].
    pub attitude_rad: f64,
    /// Linear velocity, additive [m/s].
    pub velocity_mps: f64,
    /// Angular velocity, additive [rad/s].
    pub angular_velocity_radps: f64,
}

impl NoiseLevels {
    /// No noise.
    pub const OFF: Self = Self {
        position_m: 0.0,
        attitude_rad: 0.0,
        velocity_mps: 0.0,
        angular_velocity_radps: 0.0,
    };

    /// The MATH.md D17 levels: 1 mm, 1 mrad, 1 mm/s, 1 mrad/s.
    pub const DEFAULT: Self = Self {
        position_m: 1e-3,
        attitude_rad: 1e-3,
        velocity_mps: 1e-3,
        angular_velocity_radps: 1e-3,
    };

    /// Every level multiplied by `k`.
    #[must_use]
    pub fn scaled(&self, k: f64) -> Self {
        Self {
            position_m: self.position_m * k,
            attitude_rad: self.attitude_rad * k,
            velocity_mps: self.velocity_mps * k,
            angular_velocity_radps: self.angular_velocity_radps * k,
        }
    }

    /// True when every level is zero.
    #[must_use]
    pub fn is_off(&self) -> bool {
        *self == Self::OFF
    }
}

/// xoshiro256++ (Blackman and Vigna), a small, fast, well-tested generator.
#[derive(Clone, Debug)]
pub struct Rng {
    s: [u64; 4],
}

impl Rng {
    /// A generator whose whole state comes from `seed` through splitmix64.
    #[must_use]
    pub fn seeded(seed: u64) -> Self {
        let mut x = seed;
        let mut next = || {
            x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = x;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^ (z >> 31)
        };
        Self {
            s: [next(), next(), next(), next()],
        }
    }

    /// The next 64 random bits.
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        let s = &mut self.s;
        let result = s[0].wrapping_add(s[3]).rotate_left(23).wrapping_add(s[0]);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        result
    }

    /// Uniform on (0, 1]: never zero, so its logarithm is finite.
    #[inline]
    pub fn uniform_open0(&mut self) -> f64 {
        ((self.next_u64() >> 11) + 1) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Two independent standard normal samples (Box-Muller).
    #[inline]
    pub fn normal_pair(&mut self) -> (f64, f64) {
        let r = libm::sqrt(-2.0 * libm::log(self.uniform_open0()));
        let theta = 2.0 * core::f64::consts::PI * self.uniform_open0();
        (r * libm::cos(theta), r * libm::sin(theta))
    }
}

/// A seeded noise source that corrupts measurements.
#[derive(Clone, Debug)]
pub struct MeasurementNoise {
    levels: NoiseLevels,
    rng: Rng,
}

impl MeasurementNoise {
    /// Noise at `levels`, from `seed`.
    #[must_use]
    pub fn new(levels: NoiseLevels, seed: u64) -> Self {
        Self {
            levels,
            rng: Rng::seeded(seed),
        }
    }

    /// The levels in use.
    #[must_use]
    pub fn levels(&self) -> &NoiseLevels {
        &self.levels
    }

    /// The measurement `truth` would give with noise: position, attitude (a
    /// small rotation composed on the body side, `q ⊗ exp(δθ/2)`), velocity and
    /// angular velocity, in that order of draws.
    pub fn corrupt(&mut self, truth: &Measurement) -> Measurement {
        let mut z = [0.0; 12];
        for pair in z.chunks_exact_mut(2) {
            (pair[0], pair[1]) = self.rng.normal_pair();
        }
        let l = &self.levels;
        let dp = Vector3::new(z[0], z[1], z[2]) * l.position_m;
        let dtheta = Vector3::new(z[3], z[4], z[5]) * l.attitude_rad;
        let dv = Vector3::new(z[6], z[7], z[8]) * l.velocity_mps;
        let dw = Vector3::new(z[9], z[10], z[11]) * l.angular_velocity_radps;
        let mut attitude = truth.attitude * from_rotation_vector(&dtheta);
        if attitude.w < 0.0 {
            attitude = -attitude;
        }
        Measurement {
            position: truth.position + dp,
            attitude,
            velocity: truth.velocity + dv,
            angular_velocity: truth.angular_velocity + dw,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_seed_same_stream_different_seed_different_stream() {
        let (mut a, mut b, mut c) = (Rng::seeded(7), Rng::seeded(7), Rng::seeded(8));
        let xs: [u64; 4] = core::array::from_fn(|_| a.next_u64());
        let ys: [u64; 4] = core::array::from_fn(|_| b.next_u64());
        let zs: [u64; 4] = core::array::from_fn(|_| c.next_u64());
        assert_eq!(xs, ys);
        assert_ne!(xs, zs);
    }

    #[test]
    fn normal_samples_have_unit_variance() {
        let mut rng = Rng::seeded(2025);
        let n = 200_000;
        let (mut sum, mut sum2) = (0.0, 0.0);
        for _ in 0..n / 2 {
            let (a, b) = rng.normal_pair();
            sum += a + b;
            sum2 += a * a + b * b;
        }
        let mean = sum / n as f64;
        let var = sum2 / n as f64 - mean * mean;
        // 5σ bounds for n = 2e5: mean ±0.011, variance ±0.016.
        assert!(mean.abs() < 0.011, "mean {mean}");
        assert!((var - 1.0).abs() < 0.016, "variance {var}");
    }

    #[test]
    fn off_noise_changes_nothing() {
        let truth = Measurement {
            position: Vector3::new(1.0, 2.0, 3.0),
            attitude: Quaternion::new(0.6, 0.8, 0.0, 0.0),
            velocity: Vector3::new(0.1, 0.2, 0.3),
            angular_velocity: Vector3::new(-0.1, 0.0, 0.1),
        };
        let mut noise = MeasurementNoise::new(NoiseLevels::OFF, 1);
        let m = noise.corrupt(&truth);
        assert_eq!(m.position, truth.position);
        assert!((m.attitude.coords - truth.attitude.coords).norm() < 1e-16);
    }
}
