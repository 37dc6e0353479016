//! The four control laws (eqs. 28-33 and 48 as read in MATH.md D7-D14) and
//! the model compensation they share.
//!
//! Owns the gains, the reaching laws and the map from a commanded relative
//! acceleration to a wrench. Every law assigns
//!
//! `F_u = M[acc] + V_BI × (M V_BI) - F_g`,
//!
//! with its own `acc`: for the sliding-mode laws `acc = reach(s) - c k1 ė +
//! V̇^B_DI` on the surface `s = V_BD + c k1 e` (D7), for PD
//! `acc = -kp c e - kd V_BD + V̇^B_DI` (D14). The disturbance estimate is 0
//! (D7 d). Saturation is the caller's ([`crate::Controller`]).

use plant::disturbance::weight;
use plant::dual_quaternion::rotate_inverse;
use plant::math;
use plant::{DualVector, MassProperties};

use crate::relative::RelativeState;

/// The controller's own model of the vehicle (may differ from the plant's).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControlModel {
    /// Mass and inertia the controller assumes.
    pub body: MassProperties,
    /// Gravitational acceleration the controller assumes, along `-z` inertial [m/s²].
    pub gravity: f64,
}

impl ControlModel {
    /// `M[acc] + V_BI × (M V_BI) - F_g`: the wrench [N, N·m] that gives the
    /// relative acceleration `acc` [rad/s², m/s²] under the model.
    #[inline]
    #[must_use]
    pub fn wrench_for(&self, x: &RelativeState, acc: &DualVector) -> DualVector {
        let v = &x.body_velocity;
        let gravity_body = rotate_inverse(&x.attitude, &weight(self.body.mass, self.gravity));
        let mut w = self.body.apply(acc) + v.cross(&self.body.apply(v));
        w.re -= gravity_body;
        w
    }
}

/// How the `k3` term of eq. 31 is read (D10).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum CoshTerm {
    /// `-k3 |s|^α cosh(b s) sgn(s)`: odd in s, a true reaching term (default).
    #[default]
    Odd,
    /// `-k3 |s|^α cosh(b s)` exactly as printed: even in s, with an offset
    /// equilibrium, and divergent when `k2 <= k3`.
    Literal,
}

/// How `|s|^α` is taken on a dual vector (D11).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum PowMode {
    /// On each of the six components (default).
    #[default]
    Elementwise,
    /// One norm per part: `|s_r|^α` on the three real components, `|s_d|^α`
    /// on the three dual ones.
    Norm,
}

/// Which error the PD law's proportional term uses (D14).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum PdError {
    /// `c·e`, with e the error vector of D7 (default).
    #[default]
    Vector,
    /// The twistor Γ itself.
    Twistor,
}

/// Finite-time double-hyperbolic sliding mode (eqs. 28, 31, 33; D7-D11).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fdsm {
    /// Surface slope k1 [1/s]: the convergence rate on the surface with c = 4.
    pub k1: f64,
    /// Gain k2 of the tanh term [rad/s², m/s² per |s|^α].
    pub k2: f64,
    /// Gain k3 of the cosh term [same units as k2].
    pub k3: f64,
    /// Slope a of tanh(a s) [s/m or s/rad].
    pub a: f64,
    /// Scale b of cosh(b s) [s/m or s/rad].
    pub b: f64,
    /// Exponent α of |s|^α, in (0, 1) (D9).
    pub alpha: f64,
    /// Surface gain c in `s = V + c k1 e` (D8: 4; 1 is eq. 28 as printed).
    pub surface_gain: f64,
    /// Reading of the cosh term.
    pub cosh: CoshTerm,
    /// Reading of `|s|^α`.
    pub pow_mode: PowMode,
}

impl Default for Fdsm {
    /// Table 3: k1 = 5, k2 = 35, k3 = 10, a = 10, b = 0.1; α = 0.5, c = 4.
    fn default() -> Self {
        Self {
            k1: 5.0,
            k2: 35.0,
            k3: 10.0,
            a: 10.0,
            b: 0.1,
            alpha: 0.5,
            surface_gain: 4.0,
            cosh: CoshTerm::Odd,
            pow_mode: PowMode::Elementwise,
        }
    }
}

/// Linear sliding mode with a boundary layer (eqs. 28-29, D12).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lsm {
    /// Surface slope k1 [1/s].
    pub k1: f64,
    /// Reaching gain k2 [rad/s², m/s²].
    pub k2: f64,
    /// Boundary-layer width σ [rad/s, m/s].
    pub sigma: f64,
    /// Surface gain c (D8).
    pub surface_gain: f64,
}

impl Default for Lsm {
    /// Table 3: k1 = 5, k2 = 35, σ = 0.07; c = 4.
    fn default() -> Self {
        Self {
            k1: 5.0,
            k2: 35.0,
            sigma: 0.07,
            surface_gain: 4.0,
        }
    }
}

/// Fuzzy sliding mode (eq. 48, Table 2, D13): LSM whose reaching gain is
/// scaled per channel by a fuzzy factor κ in [0.5, 1.5].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fsm {
    /// The sliding surface and boundary layer.
    pub lsm: Lsm,
    /// The error `e_i` that maps to the fuzzy input 1 [rad-like, m].
    pub error_scale: f64,
    /// The velocity `V_BD,i` that maps to the fuzzy input 1 [rad/s, m/s].
    pub velocity_scale: f64,
}

impl Default for Fsm {
    /// LSM's Table 3 gains, inputs scaled by 0.25 and 1.0 (D13).
    fn default() -> Self {
        Self {
            lsm: Lsm::default(),
            error_scale: 0.25,
            velocity_scale: 1.0,
        }
    }
}

/// PD with model compensation (D14).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pd {
    /// Proportional gain kp [1/s²].
    pub kp: f64,
    /// Derivative gain kd [1/s].
    pub kd: f64,
    /// Surface gain c multiplying the error vector (D8).
    pub surface_gain: f64,
    /// Which error the proportional term uses.
    pub error: PdError,
}

impl Default for Pd {
    /// Table 3: kp = 20, kd = 10; c = 4.
    fn default() -> Self {
        Self {
            kp: 20.0,
            kd: 10.0,
            surface_gain: 4.0,
            error: PdError::Vector,
        }
    }
}

/// `tanh(y)` from one exponential: `(1 - e) / (1 + e)` with
/// `e = exp(-2|y|)`, the sign of `y` put back. Against libm's `tanh` (an
/// `expm1` and more) it is within a few units of 1e-16 absolute, and its
/// relative error grows only where `tanh` itself is below 1e-8, far under
/// any wrench the law's gains make of it (MATH.md D27).
#[inline]
fn tanh(y: f64) -> f64 {
    let e = math::exp(-2.0 * y.abs());
    ((1.0 - e) / (1.0 + e)).copysign(y)
}

/// `cosh(z)` from one exponential, `(E + 1/E) / 2` with `E = exp(|z|)`:
/// within an ulp or two of libm's, and infinite where it overflows, as
/// libm's is.
#[inline]
fn cosh(z: f64) -> f64 {
    let e = math::exp(z.abs());
    0.5 * (e + 1.0 / e)
}

/// `sgn(x)` with `sgn(0) = 0`.
#[inline]
fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// The boundary-layer saturation `sat(x/σ)`.
#[inline]
fn sat(x: f64, sigma: f64) -> f64 {
    (x / sigma).clamp(-1.0, 1.0)
}

/// The sliding surface `s = V_BD + c k1 e` and the rate of its error part,
/// `c k1 ė`.
#[inline]
fn surface(x: &RelativeState, k1: f64, c: f64) -> (DualVector, DualVector) {
    let ck1 = c * k1;
    let s = x.velocity + x.error.scale(ck1);
    let drift = x.error_rate.scale(ck1);
    (s, drift)
}

impl Fdsm {
    /// The reaching law of eq. 31 on the surface value `s`.
    #[must_use]
    pub fn reach(&self, s: &DualVector) -> DualVector {
        // α = 0.5 (the default) is a square root, which is exact and several
        // times cheaper than a general power.
        let power = |x: f64| {
            if self.alpha == 0.5 {
                math::sqrt(x)
            } else {
                math::pow(x, self.alpha)
            }
        };
        let pow = match self.pow_mode {
            PowMode::Elementwise => s.map(|x| power(x.abs())),
            PowMode::Norm => {
                let (pr, pd) = (power(s.re.norm()), power(s.du.norm()));
                DualVector::from_array([pr, pr, pr, pd, pd, pd])
            }
        };
        let (k2, k3, a, b) = (self.k2, self.k3, self.a, self.b);
        let shape = match self.cosh {
            CoshTerm::Odd => s.map(|x| k2 * tanh(a * x) + k3 * cosh(b * x) * sign(x)),
            CoshTerm::Literal => s.map(|x| k2 * tanh(a * x) + k3 * cosh(b * x)),
        };
        -pow.component_mul(&shape)
    }

    /// The commanded relative acceleration and the surface value.
    #[must_use]
    pub fn acceleration(&self, x: &RelativeState) -> (DualVector, DualVector) {
        let (s, drift) = surface(x, self.k1, self.surface_gain);
        (self.reach(&s) - drift + x.desired_acceleration, s)
    }
}

impl Lsm {
    /// The commanded relative acceleration and the surface value.
    #[must_use]
    pub fn acceleration(&self, x: &RelativeState) -> (DualVector, DualVector) {
        let (s, drift) = surface(x, self.k1, self.surface_gain);
        let reach = s.map(|v| -self.k2 * sat(v, self.sigma));
        (reach - drift + x.desired_acceleration, s)
    }
}

/// Table 2 as λ values: rows `V_BD` NB..PB, columns `e` NB..PB.
const FUZZY_RULES: [[f64; 5]; 5] = [
    [1.0, 1.0, 0.5, 0.5, 1.0],
    [1.0, 0.5, 0.0, 0.5, 1.0],
    [1.0, 0.5, 0.0, 0.5, 1.0],
    [1.0, 0.5, 0.0, -0.5, 1.0],
    [1.0, 0.5, 0.0, -0.5, 1.0],
];

/// Memberships of `x` (clipped to [-1, 1]) in five uniform triangles centred
/// at -1, -0.5, 0, 0.5, 1 with half-width 0.5: the lower set's index and the
/// weights of it and the next one (they sum to 1).
#[inline]
fn memberships(x: f64) -> (usize, f64, f64) {
    let u = (x.clamp(-1.0, 1.0) + 1.0) * 2.0; // in [0, 4]
    let j = (math::floor(u) as usize).min(3);
    let frac = u - j as f64;
    (j, 1.0 - frac, frac)
}

impl Fsm {
    /// κ = 1 + ½λ for one channel, λ by product inference and weighted-average
    /// defuzzification over Table 2.
    #[must_use]
    pub fn gain_factor(&self, error: f64, velocity: f64) -> f64 {
        let (je, we0, we1) = memberships(error / self.error_scale);
        let (jv, wv0, wv1) = memberships(velocity / self.velocity_scale);
        let weights = [(jv, wv0), (jv + 1, wv1)];
        let columns = [(je, we0), (je + 1, we1)];
        let (mut num, mut den) = (0.0, 0.0);
        for (r, wr) in weights {
            for (c, wc) in columns {
                let w = wr * wc;
                num += w * FUZZY_RULES[r][c];
                den += w;
            }
        }
        let lambda = if den > 0.0 { num / den } else { 0.0 };
        1.0 + 0.5 * lambda
    }

    /// The commanded relative acceleration and the surface value.
    #[must_use]
    pub fn acceleration(&self, x: &RelativeState) -> (DualVector, DualVector) {
        let l = &self.lsm;
        let (s, drift) = surface(x, l.k1, l.surface_gain);
        let e = x.error.to_array();
        let v = x.velocity.to_array();
        let s_arr = s.to_array();
        let reach: [f64; 6] =
            core::array::from_fn(|i| -l.k2 * self.gain_factor(e[i], v[i]) * sat(s_arr[i], l.sigma));
        (
            DualVector::from_array(reach) - drift + x.desired_acceleration,
            s,
        )
    }
}

impl Pd {
    /// The commanded relative acceleration and the error it acts on.
    #[must_use]
    pub fn acceleration(&self, x: &RelativeState) -> (DualVector, DualVector) {
        let err = match self.error {
            PdError::Vector => x.error.scale(self.surface_gain),
            PdError::Twistor => {
                let g = x.pose.twistor();
                DualVector::new(g.p, g.b)
            }
        };
        let acc = -err.scale(self.kp) - x.velocity.scale(self.kd) + x.desired_acceleration;
        (acc, err)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fuzzy_factor_follows_table_2_at_the_set_centres() {
        let f = Fsm::default();
        // e = 0 (ZO), V = 0 (ZO): λ = ZO, κ = 1.
        assert_eq!(f.gain_factor(0.0, 0.0), 1.0);
        // e = PB, V = NB: λ = PB, κ = 1.5.
        assert_eq!(f.gain_factor(0.25, -1.0), 1.5);
        // e = PS, V = PB: λ = NS, κ = 0.75.
        assert_eq!(f.gain_factor(0.125, 1.0), 0.75);
        // Beyond the universe the input is clipped.
        assert_eq!(f.gain_factor(10.0, -10.0), f.gain_factor(0.25, -1.0));
    }

    #[test]
    fn fuzzy_factor_stays_in_its_range() {
        let f = Fsm::default();
        for i in -40..=40 {
            for j in -40..=40 {
                let k = f.gain_factor(i as f64 * 0.01, j as f64 * 0.05);
                assert!((0.5..=1.5).contains(&k), "κ = {k}");
            }
        }
    }

    #[test]
    fn odd_reaching_law_opposes_s_and_literal_does_not() {
        let s = DualVector::from_array([0.1, -0.1, 0.0, 2.0, -2.0, 1e-3]);
        let odd = Fdsm::default().reach(&s).to_array();
        let lit = Fdsm {
            cosh: CoshTerm::Literal,
            ..Fdsm::default()
        }
        .reach(&s)
        .to_array();
        let sv = s.to_array();
        for i in 0..6 {
            assert!(odd[i] * sv[i] <= 0.0, "component {i}");
        }
        // Literal: the even k3 term always pushes towards negative s, so it
        // agrees with the odd form for s > 0 and pulls a negative s back less.
        assert!(lit[1] < odd[1]);
        assert_eq!(lit[0], odd[0]);
        assert_eq!(odd[2], 0.0);
    }
}
