//! The twistor kinematics of eq. 15 against the dual-quaternion kinematics of
//! eq. 4 (MATH.md D4, D5).
//!
//! What they prove:
//!
//! - integrating eq. 15 ([`Twistor::rate`], classical RK4, h = 1 ms, the shadow
//!   switch [`Twistor::canonical`] after each full step) for 20 s under a
//!   time-varying body velocity whose attitude passes 180° (|p| = 1) at least
//!   twice gives the same poses as integrating `qh' = ½ qh V` (eq. 4) with the
//!   same RK4, to 1e-12 in rotation matrix and position;
//! - a central difference of `Γ(qh(t))` along eq. 4 matches
//!   [`Twistor::rate`], on both sides of the shadow (|p| < 1 and |p| > 1).
//!
//! Set `PLANT_TEST_RESIDUALS=1` (and run with `--nocapture`) to print the
//! residuals beside their tolerances.

mod common;

use core::f64::consts::PI;

use plant::dual::DualVector;
use plant::dual_quaternion::{from_rotation_vector, rotation_matrix, DualQuaternion};
use plant::nalgebra::{Quaternion, Vector3};
use plant::twistor::Twistor;
use proptest::prelude::*;

use common::{m_dist, max_abs, report, tw_dist};

// ---------------------------------------------------------------- helpers --

/// `V` as the pure dual quaternion `[0, ω] + ε [0, v]`.
fn pure_dq(v: &DualVector) -> DualQuaternion {
    DualQuaternion::from_dual_vector(v)
}

/// Eq. 4: `qh' = ½ qh V`, `V` in the moving frame.
fn dq_rate(qh: &DualQuaternion, v: &DualVector) -> DualQuaternion {
    (*qh * pure_dq(v)).scale(0.5)
}

/// One classical RK4 step of eq. 4 under the velocity history `vel`.
fn rk4_dual_quaternion(
    qh: &DualQuaternion,
    vel: impl Fn(f64) -> DualVector,
    t: f64,
    h: f64,
) -> DualQuaternion {
    let k1 = dq_rate(qh, &vel(t));
    let k2 = dq_rate(&(*qh + k1.scale(0.5 * h)), &vel(t + 0.5 * h));
    let k3 = dq_rate(&(*qh + k2.scale(0.5 * h)), &vel(t + 0.5 * h));
    let k4 = dq_rate(&(*qh + k3.scale(h)), &vel(t + h));
    *qh + (k1 + k2.scale(2.0) + k3.scale(2.0) + k4).scale(h / 6.0)
}

/// One classical RK4 step of eq. 15 under the velocity history `vel`, with no
/// shadow switch (the caller applies it after the step).
fn rk4_twistor(g: &Twistor, vel: impl Fn(f64) -> DualVector, t: f64, h: f64) -> Twistor {
    let k1 = g.rate(&vel(t));
    let k2 = g.add_scaled(&k1, 0.5 * h).rate(&vel(t + 0.5 * h));
    let k3 = g.add_scaled(&k2, 0.5 * h).rate(&vel(t + 0.5 * h));
    let k4 = g.add_scaled(&k3, h).rate(&vel(t + h));
    g.add_scaled(&k1, h / 6.0)
        .add_scaled(&k2, h / 3.0)
        .add_scaled(&k3, h / 3.0)
        .add_scaled(&k4, h / 6.0)
}

/// Eq. 6 taken literally, `(qh+1)⁻¹(qh−1)`, with no hemisphere choice: for
/// `q_0 < 0` it is the twistor with |p| > 1.
fn literal_eq6(qh: &DualQuaternion) -> Twistor {
    let one = DualQuaternion::identity();
    let g = (*qh + one)
        .try_inverse()
        .expect("qh is not near -1 for the generated inputs")
        * (*qh - one);
    let v = g.vector();
    Twistor::new(v.re, v.du)
}

/// The body velocity of the long run: a roll of about π/5 rad/s (two full
/// turns in 20 s, so the attitude passes 180° near t = 5 s and 15 s), a
/// wobble about the other axes, and a varying linear velocity.
fn long_run_velocity(t: f64) -> DualVector {
    DualVector::new(
        Vector3::new(
            PI / 5.0 * (1.0 + 0.3 * (0.9 * t).sin()),
            0.4 * (0.5 * t).sin(),
            0.3 * (0.3 * t).cos(),
        ),
        Vector3::new(
            0.3 + 0.5 * t.sin(),
            1.0 * (0.7 * t).cos(),
            -0.2 + 0.4 * (0.2 * t).sin(),
        ),
    )
}

// ------------------------------------------------------------------ tests --

/// Eq. 15 with RK4 and the shadow switch after each full step tracks eq. 4
/// with the same RK4 for 20 s at h = 1 ms, through at least two switches:
/// rotation matrices within 1e-12, positions (inertial frame, up to ~10 m)
/// within 1e-12 m, at every step.
#[test]
fn eq15_with_the_shadow_switch_tracks_eq4_for_20_seconds() {
    let h = 1e-3;
    let steps = 20_000;
    let q0 = from_rotation_vector(&Vector3::new(0.3, -0.2, 0.1));
    let r0 = Vector3::new(1.0, 2.0, -0.5);
    let mut g = Twistor::from_attitude_position(&q0, &r0);
    let mut qh = DualQuaternion::from_pose(&q0, &r0);
    let (mut switches, mut worst_r, mut worst_pos, mut largest_r) = (0, 0.0f64, 0.0f64, 0.0f64);
    let (tol_r, tol_pos) = (1e-12, 1e-12);
    for k in 0..steps {
        let t = f64::from(k) * h;
        let next = rk4_twistor(&g, long_run_velocity, t, h);
        if next.needs_shadow() {
            switches += 1;
        }
        g = next.canonical();
        assert!(g.p.norm() <= 1.0, "canonical keeps |p| <= 1");
        qh = rk4_dual_quaternion(&qh, long_run_velocity, t, h);

        let d_r = m_dist(&rotation_matrix(&g.attitude()), &rotation_matrix(&qh.re));
        let r_o = qh.position_outer();
        let d_pos = max_abs((g.position_outer() - r_o).iter().copied());
        worst_r = worst_r.max(d_r);
        worst_pos = worst_pos.max(d_pos);
        largest_r = largest_r.max(r_o.norm());
        assert!(
            d_r <= tol_r && d_pos <= tol_pos,
            "t = {:.3} s: rotation residual {d_r:e}, position residual {d_pos:e} m",
            t + h
        );
    }
    report("20 s rotation matrix", worst_r, tol_r);
    report("20 s position", worst_pos, tol_pos);
    report(
        "20 s unit-norm drift of qh",
        (qh.re.norm() - 1.0).abs(),
        1e-12,
    );
    if std::env::var_os("PLANT_TEST_RESIDUALS").is_some() {
        eprintln!("INFO switches {switches}, largest |r| {largest_r:.3} m");
    }
    assert!(
        switches >= 2,
        "the attitude must pass |p| = 1 at least twice, switched {switches} times"
    );
    assert!(
        largest_r > 4.0,
        "the vehicle must move: largest |r| {largest_r}"
    );
}

fn unit_axis() -> impl Strategy<Value = Vector3<f64>> {
    prop::array::uniform3(-1.0..1.0f64)
        .prop_map(Vector3::from)
        .prop_filter("axis not degenerate", |a| a.norm() > 0.1)
        .prop_map(|a| a.normalize())
}

fn vec3(r: f64) -> impl Strategy<Value = Vector3<f64>> {
    prop::array::uniform3(-r..r).prop_map(Vector3::from)
}

proptest! {
    /// A central difference (step 1e-6 s) of the literal `Γ(qh(t))` along
    /// eq. 4 matches `Twistor::rate` within 1e-10 relative to
    /// `(1 + |Γ|)²(1 + |V|)`, for rotation angles up to 5.5 rad, so on both
    /// sides of the shadow (|p| up to 5). `qh(±δ)` is one RK4 step of eq. 4,
    /// whose error (δ|V|)⁵/120 is far below rounding.
    #[test]
    fn twistor_rate_matches_a_central_difference_along_eq4(
        n in unit_axis(),
        angle in 0.0..5.5f64,
        r_a in vec3(10.0),
        w in vec3(5.0),
        v in vec3(5.0),
    ) {
        let q: Quaternion<f64> = from_rotation_vector(&(n * angle));
        let qh = DualQuaternion::from_pose(&q, &r_a);
        let vel = DualVector::new(w, v);
        let delta = 1e-6;
        let plus = literal_eq6(&rk4_dual_quaternion(&qh, |_| vel, 0.0, delta));
        let minus = literal_eq6(&rk4_dual_quaternion(&qh, |_| vel, 0.0, -delta));
        let fd = Twistor::new(
            (plus.p - minus.p) / (2.0 * delta),
            (plus.b - minus.b) / (2.0 * delta),
        );
        let g = literal_eq6(&qh);
        let s = (1.0 + g.p.norm() + g.b.norm()).powi(2) * (1.0 + w.norm() + v.norm());
        let tol = 1e-10 * s;
        let d = tw_dist(&fd, &g.rate(&vel));
        report("central difference of Γ(qh(t)), absolute", d, tol);
        prop_assert!(d <= tol, "residual {:e} exceeds {:e}", d, tol);
        if q.w >= 0.0 {
            // Here the literal eq. 6 is the twistor the plant uses.
            let d = tw_dist(&g, &Twistor::from_dual_quaternion(&qh));
            let tol = 4e-15 * (1.0 + r_a.norm());
            prop_assert!(d <= tol, "literal eq. 6 differs from from_dual_quaternion by {:e}", d);
        }
    }
}
