//! What a sensor suite reports of the vehicle, and seeded measurement noise
//! (MATH.md D17).
//!
//! Owns the measured absolute state (the message a flight board receives) and
//! a deterministic noise source: a xoshiro256++ generator seeded through
//! splitmix64, Gaussian samples by the ziggurat ([`Ziggurat`]). The same
//! seed gives the same noise stream; twelve samples are drawn per
//! measurement whatever the (non-zero) levels, so changing a level rescales
//! the noise without reshuffling it. With every level zero nothing is drawn.
//!
//! **The stream is part of the log format.** `octohil replay` draws each
//! cycle's measured state again from the seed in the log and holds it to
//! the one the plant logged, bit for bit, for logs of every earlier
//! version: the generator, the ziggurat's tables and its accept and reject
//! decisions must not change. A faster formulation must give the same bits
//! (the reference traces and `executive/tests/log_formats.rs` tell).

use nalgebra::{Quaternion, Vector3};

use crate::dual_quaternion::from_rotation_vector;
use crate::math;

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
        // The thirteen numbers side by side rather than a chain of four
        // iterators: this runs every cycle, and the array compiles to
        // straight-line compares.
        let (p, q, v, w) = (
            &self.position,
            &self.attitude.coords,
            &self.velocity,
            &self.angular_velocity,
        );
        [
            p.x, p.y, p.z, q.x, q.y, q.z, q.w, v.x, v.y, v.z, w.x, w.y, w.z,
        ]
        .iter()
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

    /// Two independent standard normal samples (Box-Muller). Kept as a
    /// reference for the tests of [`Ziggurat`].
    #[inline]
    pub fn normal_pair(&mut self) -> (f64, f64) {
        let r = math::sqrt(-2.0 * math::ln(self.uniform_open0()));
        let (s, c) = math::sin_cos(2.0 * core::f64::consts::PI * self.uniform_open0());
        (r * c, r * s)
    }
}

/// Layers of the ziggurat.
const LAYERS: usize = 128;
/// Start of the tail, for 128 layers.
const TAIL_START: f64 = 3.442_619_855_899;
/// Area of each layer, for 128 layers.
const LAYER_AREA: f64 = 9.912_563_035_262_17e-3;

/// Standard normal samples by the ziggurat method (Marsaglia and Tsang, with
/// Doornik's exact-tail construction): one 64-bit draw and a table look-up
/// for 98 % of the samples, against a logarithm, a square root and a sine
/// per sample for Box-Muller. The measurement noise is most of a cycle's cost
/// otherwise. The tables are computed once, without allocation.
#[derive(Clone, Debug)]
pub struct Ziggurat {
    /// Right edges of the layers, `x[0]` the base's equivalent width.
    x: [f64; LAYERS + 1],
    /// `x[i+1] / x[i]`: below it a sample is inside the layer's rectangle.
    ratio: [f64; LAYERS],
}

impl Default for Ziggurat {
    fn default() -> Self {
        Self::new()
    }
}

impl Ziggurat {
    /// Builds the tables.
    #[must_use]
    pub fn new() -> Self {
        let mut x = [0.0; LAYERS + 1];
        let mut f = math::exp(-0.5 * TAIL_START * TAIL_START);
        x[0] = LAYER_AREA / f;
        x[1] = TAIL_START;
        for i in 2..LAYERS {
            x[i] = math::sqrt(-2.0 * math::ln(LAYER_AREA / x[i - 1] + f));
            f = math::exp(-0.5 * x[i] * x[i]);
        }
        x[LAYERS] = 0.0;
        let ratio = core::array::from_fn(|i| x[i + 1] / x[i]);
        Self { x, ratio }
    }

    /// One standard normal sample. The rectangle test, taken by 98 % of
    /// the draws, is inlined into the caller; the wedges and the tail,
    /// with their logarithms and exponentials, are a cold call, so the
    /// common path saves no registers for them.
    #[inline]
    pub fn sample(&self, rng: &mut Rng) -> f64 {
        let bits = rng.next_u64();
        let i = (bits & (LAYERS as u64 - 1)) as usize;
        let u = Self::signed_uniform(bits);
        if u.abs() < self.ratio[i] {
            return u * self.x[i];
        }
        self.outside_rectangle(rng, i, u)
    }

    /// `bits`' 53 high bits as a uniform on [-1, 1). Below 2^53 the signed
    /// conversion gives the same double as the unsigned one, in one
    /// instruction instead of x86's several.
    #[inline]
    fn signed_uniform(bits: u64) -> f64 {
        2.0 * (((bits >> 11) as i64) as f64 * (1.0 / (1u64 << 53) as f64)) - 1.0
    }

    /// The draw `(i, u)` fell outside its layer's rectangle: the wedge test,
    /// or the tail for the base layer, and new draws until one is taken.
    #[cold]
    #[inline(never)]
    fn outside_rectangle(&self, rng: &mut Rng, mut i: usize, mut u: f64) -> f64 {
        loop {
            if i == 0 {
                return Self::tail(rng, u < 0.0);
            }
            let x = u * self.x[i];
            let f0 = math::exp(-0.5 * (self.x[i] * self.x[i] - x * x));
            let f1 = math::exp(-0.5 * (self.x[i + 1] * self.x[i + 1] - x * x));
            if f1 + rng.uniform_open0() * (f0 - f1) < 1.0 {
                return x;
            }
            let bits = rng.next_u64();
            i = (bits & (LAYERS as u64 - 1)) as usize;
            u = Self::signed_uniform(bits);
            if u.abs() < self.ratio[i] {
                return u * self.x[i];
            }
        }
    }

    /// A sample beyond the tail start (Marsaglia's method).
    fn tail(rng: &mut Rng, negative: bool) -> f64 {
        loop {
            let x = math::ln(rng.uniform_open0()) / TAIL_START;
            let y = math::ln(rng.uniform_open0());
            if -2.0 * y >= x * x {
                return if negative {
                    x - TAIL_START
                } else {
                    TAIL_START - x
                };
            }
        }
    }
}

/// A seeded stream of standard normal samples: the generator and the
/// ziggurat that every noise source (measurements, gusts, sensors, faults)
/// draws from, each with a seed of its own.
#[derive(Clone, Debug)]
pub struct NormalStream {
    rng: Rng,
    normal: Ziggurat,
}

impl NormalStream {
    /// The stream of `seed`.
    #[must_use]
    pub fn seeded(seed: u64) -> Self {
        Self {
            rng: Rng::seeded(seed),
            normal: Ziggurat::new(),
        }
    }

    /// The next sample.
    #[inline]
    pub fn sample(&mut self) -> f64 {
        self.normal.sample(&mut self.rng)
    }
}

/// A seeded noise source that corrupts measurements.
#[derive(Clone, Debug)]
pub struct MeasurementNoise {
    levels: NoiseLevels,
    normal: NormalStream,
}

impl MeasurementNoise {
    /// Noise at `levels`, from `seed`.
    #[must_use]
    pub fn new(levels: NoiseLevels, seed: u64) -> Self {
        Self {
            levels,
            normal: NormalStream::seeded(seed),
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
        if self.levels.is_off() {
            // Nothing to add, so nothing to draw.
            return *truth;
        }
        let z: [f64; 12] = core::array::from_fn(|_| self.normal.sample());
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

    fn moments(samples: impl Iterator<Item = f64>) -> (f64, f64, f64, f64) {
        let (mut n, mut s1, mut s2, mut s4, mut tail) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for x in samples {
            n += 1.0;
            s1 += x;
            s2 += x * x;
            s4 += x * x * x * x;
            if x.abs() > 3.0 {
                tail += 1.0;
            }
        }
        (s1 / n, s2 / n, s4 / n, tail / n)
    }

    /// The moments of 2e5 `samples` are a standard normal's: mean,
    /// variance, the fourth moment (3 for a normal; a wrong ziggurat layer
    /// table shows here) and the 3σ tail share.
    fn assert_standard_normal(samples: impl Iterator<Item = f64>) {
        let (mean, var, m4, tail) = moments(samples);
        // 5σ bounds for n = 2e5: mean ±0.011, variance ±0.016.
        assert!(mean.abs() < 0.011, "mean {mean}");
        assert!((var - 1.0).abs() < 0.016, "variance {var}");
        assert!((m4 - 3.0).abs() < 0.12, "fourth moment {m4}");
        assert!((tail - 0.0027).abs() < 0.0006, "share beyond 3σ {tail}");
    }

    #[test]
    fn box_muller_samples_are_standard_normal() {
        let mut rng = Rng::seeded(2025);
        assert_standard_normal((0..100_000).flat_map(|_| {
            let (a, b) = rng.normal_pair();
            [a, b]
        }));
    }

    #[test]
    fn ziggurat_samples_are_standard_normal() {
        let mut rng = Rng::seeded(2025);
        let z = Ziggurat::new();
        assert_standard_normal((0..200_000).map(|_| z.sample(&mut rng)));
    }

    #[test]
    fn ziggurat_tail_is_reached_and_symmetric() {
        let mut rng = Rng::seeded(9);
        let z = Ziggurat::new();
        let (mut above, mut below) = (0, 0);
        for _ in 0..2_000_000 {
            let x = z.sample(&mut rng);
            if x > TAIL_START {
                above += 1;
            } else if x < -TAIL_START {
                below += 1;
            }
        }
        // P(x > 3.4426) = 2.88e-4: about 576 of 2e6 draws on each side.
        for (side, count) in [("above", above), ("below", below)] {
            assert!((450..=710).contains(&count), "{side}: {count}");
        }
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
