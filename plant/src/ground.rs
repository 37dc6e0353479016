//! A flat ground at inertial `z = 0` that the vehicle stands on, takes off
//! from and lands on, through a landing gear: a spring and a damper that
//! push (never pull), Coulomb friction, and a hard stop at the end of the
//! gear's travel.
//!
//! **Why a gear and not a rigid plane.** A rigid plane stops a landing
//! within one step: at 250 Hz a touchdown at 0.7 m/s is a 19 g spike on the
//! accelerometer, beyond the ±16 g that a flight board's IMU (and PX4 SITL,
//! which keeps samples as int16) can hold, so the reading wraps and the
//! board's estimator loses its height. The gear spreads the stop over its
//! stroke: critically damped at `ω = √(k/m)`, the largest specific force of
//! a touchdown at `v` is about `2 ω v` (the damper's `c v / m` at contact),
//! 10 g at 2 m/s with the defaults (MATH.md D22).
//!
//! **How it acts.** After each free integration step that ends with the gear
//! on the ground, one impulse is applied to the vertical velocity: the
//! spring's force at the start of the step plus the damper's at its end
//! (implicit, so a stiff damper stays stable at any step). The force is
//! taken as constant over the step, so the position moves by half the
//! impulse times the step. The reference point stands at `z = 0` when the
//! gear carries the vehicle's weight (the gear touches at `z = m g / k`), so
//! a vehicle at rest on the ground stays exactly at rest there. Then:
//!
//! - the horizontal velocity is reduced by at most `μ` times the normal
//!   impulse (friction never reverses the motion);
//! - the attitude is levelled about its heading and the body rates stopped:
//!   the gear stands on the plane. Tipping over is not modelled;
//! - below the gear's travel the plane is rigid: height `−travel`, a
//!   downward velocity stopped.
//!
//! A step that starts and ends with the gear clear is left alone, so the
//! vehicle lifts off as soon as its thrust exceeds its weight. The forces the
//! ground applied show in the change of velocity over the step, which is what
//! the synthesized accelerometer reads ([`crate::sensors`]). Pure, any
//! formulation: it acts on the [`Measurement`] of a state.

use nalgebra::{Quaternion, Vector3};

use crate::dual_quaternion::{rotate, rotate_inverse};
use crate::measurement::Measurement;

/// The ground's and the landing gear's parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ground {
    /// Coulomb friction coefficient `μ` between the landing gear and the
    /// ground.
    pub friction: f64,
    /// The gear's spring, over its whole stroke [N/m].
    pub stiffness_n_per_m: f64,
    /// The gear's damper [N·s/m].
    pub damping_n_s_per_m: f64,
    /// How far the gear compresses below its rest before it bottoms out on
    /// a rigid stop [m].
    pub travel_m: f64,
    /// The vehicle's mass [kg].
    pub mass_kg: f64,
    /// Gravity [m/s²].
    pub gravity: f64,
}

impl Default for Ground {
    /// The defaults for Table 3's 1.282 kg vehicle (MATH.md D22): critically
    /// damped at 25 rad/s, 1.6 cm of sag, 10 cm of travel.
    fn default() -> Self {
        Self {
            friction: 0.5,
            stiffness_n_per_m: 800.0,
            damping_n_s_per_m: 64.0,
            travel_m: 0.1,
            mass_kg: 1.282,
            gravity: 9.81,
        }
    }
}

/// The attitude with the same heading as `q` (its body x projected on the
/// ground), level. A body x that points straight up or down keeps no heading
/// and gives heading east.
#[must_use]
pub fn levelled(q: &Quaternion<f64>) -> Quaternion<f64> {
    let nose = rotate(q, &Vector3::x());
    let heading = if nose.x.abs() + nose.y.abs() > 1e-9 {
        libm::atan2(nose.y, nose.x)
    } else {
        0.0
    };
    let (s, c) = crate::math::sin_cos(0.5 * heading);
    Quaternion::new(c, 0.0, 0.0, s)
}

impl Ground {
    /// The height [m] at which the extended gear first touches: where the
    /// spring carries the weight with the reference point at 0.
    #[must_use]
    pub fn touch_height_m(&self) -> f64 {
        self.mass_kg * self.gravity / self.stiffness_n_per_m
    }

    /// The state after the ground has acted on `free`, the state a free step
    /// of `h` seconds reached from `before`; `None` when the gear was clear
    /// of the ground all through the step.
    #[must_use]
    pub fn resolve(&self, before: &Measurement, free: &Measurement, h: f64) -> Option<Measurement> {
        let touch = self.touch_height_m();
        if free.position.z >= touch && before.position.z >= touch {
            return None;
        }
        let compression = (touch - before.position.z).max(0.0);
        let mut v = rotate(&free.attitude, &free.velocity);
        let per_kg = h / self.mass_kg;
        let pushed = (v.z + per_kg * self.stiffness_n_per_m * compression)
            / (1.0 + per_kg * self.damping_n_s_per_m);
        // The gear pushes and never pulls.
        let mut impulse = (pushed - v.z).max(0.0);
        let mut z = free.position.z + 0.5 * h * impulse;
        v.z += impulse;
        if z < -self.travel_m {
            z = -self.travel_m;
            impulse += (-v.z).max(0.0);
            v.z = v.z.max(0.0);
        }
        let horizontal = libm::hypot(v.x, v.y);
        if horizontal > 0.0 {
            let keep = (horizontal - self.friction * impulse).max(0.0) / horizontal;
            v.x *= keep;
            v.y *= keep;
        }
        let attitude = levelled(&free.attitude);
        Some(Measurement {
            position: Vector3::new(free.position.x, free.position.y, z),
            attitude,
            velocity: rotate_inverse(&attitude, &v),
            angular_velocity: Vector3::zeros(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dual_quaternion::from_rotation_vector;

    const H: f64 = 0.004;

    fn state(z: f64, v_inertial: Vector3<f64>, attitude: Quaternion<f64>) -> Measurement {
        Measurement {
            position: Vector3::new(1.0, 2.0, z),
            attitude,
            velocity: rotate_inverse(&attitude, &v_inertial),
            angular_velocity: Vector3::new(0.1, 0.2, 0.3),
        }
    }

    /// The free step of length `H` from `s` under gravity alone.
    fn falling(s: &Measurement) -> Measurement {
        let g = Ground::default().gravity;
        let mut v = rotate(&s.attitude, &s.velocity);
        let mut free = *s;
        free.position += v * H;
        free.position.z -= 0.5 * g * H * H;
        v.z -= g * H;
        free.velocity = rotate_inverse(&s.attitude, &v);
        free
    }

    fn inertial(m: &Measurement) -> Vector3<f64> {
        rotate(&m.attitude, &m.velocity)
    }

    #[test]
    fn clear_of_the_ground_nothing_happens() {
        let g = Ground::default();
        let s = state(
            g.touch_height_m(),
            Vector3::new(0.0, 0.0, 1.0),
            Quaternion::identity(),
        );
        assert_eq!(g.resolve(&s, &s, H), None);
    }

    #[test]
    fn at_rest_on_the_gear_it_stays_exactly() {
        let g = Ground::default();
        let mut s = state(0.0, Vector3::zeros(), Quaternion::identity());
        for _ in 0..1000 {
            s = g.resolve(&s, &falling(&s), H).expect("standing");
        }
        assert!(s.position.z.abs() < 1e-12, "{}", s.position.z);
        assert!(inertial(&s).norm() < 1e-12, "{}", inertial(&s));
    }

    #[test]
    fn the_first_touch_is_the_damper_alone_and_levels() {
        let g = Ground::default();
        let q = from_rotation_vector(&Vector3::new(0.05, -0.03, 1.0));
        let before = state(g.touch_height_m() + 1e-4, Vector3::new(0.0, 0.0, -2.0), q);
        let free = falling(&before);
        let r = g.resolve(&before, &free, H).expect("touching");
        let dv = inertial(&r).z - inertial(&free).z;
        let c_per_kg = g.damping_n_s_per_m / g.mass_kg;
        let expected = -inertial(&free).z * c_per_kg * H / (1.0 + c_per_kg * H);
        assert!((dv - expected).abs() < 1e-12, "{dv} vs {expected}");
        assert_eq!(r.angular_velocity, Vector3::zeros());
        let up = rotate(&r.attitude, &Vector3::z());
        assert!((up - Vector3::z()).norm() < 1e-15);
        let (nose, was) = (
            rotate(&r.attitude, &Vector3::x()),
            rotate(&q, &Vector3::x()),
        );
        assert!((libm::atan2(nose.y, nose.x) - libm::atan2(was.y, was.x)).abs() < 1e-12);
    }

    #[test]
    fn the_gear_never_pulls_a_vehicle_that_climbs_out() {
        let g = Ground::default();
        let before = state(
            0.5 * g.touch_height_m(),
            Vector3::new(0.0, 0.0, 3.0),
            Quaternion::identity(),
        );
        let mut free = before;
        free.position.z += 3.0 * H;
        let r = g
            .resolve(&before, &free, H)
            .expect("in contact at the start");
        assert!(inertial(&r).z >= 3.0 - 1e-15, "{}", inertial(&r));
    }

    #[test]
    fn past_its_travel_the_stop_is_rigid() {
        let g = Ground::default();
        let before = state(
            -g.travel_m + 1e-3,
            Vector3::new(0.0, 0.0, -20.0),
            Quaternion::identity(),
        );
        let r = g.resolve(&before, &falling(&before), H).expect("touching");
        assert_eq!(r.position.z, -g.travel_m);
        assert!(inertial(&r).z.abs() < 1e-15);
    }

    #[test]
    fn friction_slows_a_slide_by_mu_times_the_normal_impulse() {
        let g = Ground::default();
        let before = state(0.0, Vector3::new(1.0, 0.0, 0.0), Quaternion::identity());
        let free = falling(&before);
        let r = g.resolve(&before, &free, H).expect("standing");
        let impulse = inertial(&r).z - inertial(&free).z;
        let v = inertial(&r);
        assert!((v.x - (1.0 - g.friction * impulse)).abs() < 1e-12, "{v}");
        // A small slide stops, and is never reversed.
        let before = state(0.0, Vector3::new(1e-3, -1e-3, 0.0), Quaternion::identity());
        let r = g.resolve(&before, &falling(&before), H).expect("standing");
        assert!(libm::hypot(inertial(&r).x, inertial(&r).y) < 1e-15);
    }
}
