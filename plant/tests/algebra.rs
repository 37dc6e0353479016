//! Property tests of the twistor algebra against the literal dual-quaternion
//! products of the paper, and of our dual quaternion against nalgebra's.
//!
//! What they prove (MATH.md D2-D7, equation numbers are the paper's):
//!
//! - eq. 13: `(1+Γ)(1−Γ)⁻¹` is a unit dual quaternion for any twistor, and it
//!   is [`Twistor::to_dual_quaternion`];
//! - eq. 6 and D3: the conversions between twistors, unit dual quaternions and
//!   (attitude, position) pairs round-trip, the literal eq. 6 is
//!   [`Twistor::from_dual_quaternion`], and `b = ¼B(p) r^A = Π r^O = Πᵀ r^A`
//!   (the printed eq. 8 transposed);
//! - eqs. 10-12: `Γ(−qh) = Γ(qh)⁻¹` is [`Twistor::try_shadow`] and encodes the
//!   same pose;
//! - eq. 14: `Γ = tan(α̂/4) n̂` for a screw motion, in dual-number functions;
//! - eq. 15 / D5: [`Twistor::rate`] is `¼(1+Γ)V(1−Γ)`;
//! - gravity in body axes, written out, is the rotated weight;
//! - D7: [`Twistor::error_vector`] and [`Twistor::error_vector_rate`] equal
//!   their literal products, the dual-number formula and a finite difference;
//! - D6: [`transform_to_inner`] is `qh* X qh`;
//! - our product, inverse and pose construction agree with
//!   `nalgebra::DualQuaternion` / `UnitDualQuaternion`.
//!
//! Each check bounds the largest absolute componentwise residual by a
//! tolerance stated at the check, scaled by the magnitudes involved. Set
//! `PLANT_TEST_RESIDUALS=1` (and run with `--nocapture`) to print every
//! residual beside its tolerance.

mod common;

use plant::dual::{Dual, DualVector};
use plant::dual_quaternion::{
    from_rotation_vector, rotate, rotate_inverse, rotation_matrix, transform_to_inner,
    DualQuaternion,
};
use plant::dynamics::gravity_in_body;
use plant::nalgebra::{
    self as na, Matrix3, Point3, Quaternion, Rotation3, Translation3, Unit, UnitDualQuaternion,
    UnitQuaternion, Vector3,
};
use plant::twistor::{b_times, Twistor};
use proptest::prelude::*;

use common::{m_dist, max_abs, report, tw_dist};

// ---------------------------------------------------------------- helpers --

fn dq_dist(a: &DualQuaternion, b: &DualQuaternion) -> f64 {
    max_abs(a.to_array().iter().zip(b.to_array()).map(|(x, y)| x - y))
}

fn dv_dist(a: &DualVector, b: &DualVector) -> f64 {
    max_abs(a.to_array().iter().zip(b.to_array()).map(|(x, y)| x - y))
}

fn v_dist(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    max_abs((a - b).iter().copied())
}

/// Largest absolute scalar part (`w` of the real and of the dual quaternion).
fn scalar_parts(x: &DualQuaternion) -> f64 {
    max_abs([x.re.w, x.du.w])
}

/// `residual <= tol`, printing both when `PLANT_TEST_RESIDUALS` is set.
fn within(label: &str, residual: f64, tol: f64) -> Result<(), TestCaseError> {
    report(label, residual, tol);
    prop_assert!(
        residual <= tol,
        "{}: residual {:e} exceeds tolerance {:e}",
        label,
        residual,
        tol
    );
    Ok(())
}

fn one() -> DualQuaternion {
    DualQuaternion::identity()
}

fn inv(x: &DualQuaternion) -> DualQuaternion {
    x.try_inverse()
        .expect("the real part is non-zero for every generated input")
}

/// The twistor `p + ε b` as the pure dual quaternion `[0,p] + ε[0,b]`.
fn pure_dq(g: &Twistor) -> DualQuaternion {
    DualQuaternion::from_dual_vector(&DualVector::new(g.p, g.b))
}

/// The vector part of a dual quaternion, read as a twistor.
fn as_twistor(x: &DualQuaternion) -> Twistor {
    let v = x.vector();
    Twistor::new(v.re, v.du)
}

/// Eq. 6 taken literally, `(qh+1)⁻¹(qh−1)`, with no hemisphere choice.
fn literal_eq6(qh: &DualQuaternion) -> DualQuaternion {
    inv(&(*qh + one())) * (*qh - one())
}

/// `Π(p)` as printed in eq. 9: `¼(1−|p|²)I − ½p^× + ½ppᵀ`.
fn pi_matrix(p: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::identity() * (0.25 * (1.0 - p.norm_squared())) - p.cross_matrix() * 0.5
        + p * p.transpose() * 0.5
}

// ------------------------------------------------------------- strategies --

fn vec3(r: f64) -> impl Strategy<Value = Vector3<f64>> {
    prop::array::uniform3(-r..r).prop_map(Vector3::from)
}

fn unit_axis() -> impl Strategy<Value = Vector3<f64>> {
    prop::array::uniform3(-1.0..1.0f64)
        .prop_map(Vector3::from)
        .prop_filter("axis not degenerate", |a| a.norm() > 0.1)
        .prop_map(|a| a.normalize())
}

/// A unit quaternion of rotation angle in `angle` [rad]. Angles beyond π give
/// `q_0 < 0` (the negative hemisphere).
fn rotation(angle: core::ops::Range<f64>) -> impl Strategy<Value = Quaternion<f64>> {
    (unit_axis(), angle).prop_map(|(n, a)| from_rotation_vector(&(n * a)))
}

/// A twistor anywhere: `|p|` uniform in [0, 3) (a third inside the unit ball,
/// the rest beyond it), `b` arbitrary.
fn any_twistor() -> impl Strategy<Value = Twistor> {
    (unit_axis(), 0.0..3.0f64, vec3(5.0)).prop_map(|(n, r, b)| Twistor::new(n * r, b))
}

/// A body velocity `ω + ε v`, rad/s and m/s.
fn velocity() -> impl Strategy<Value = DualVector> {
    (vec3(5.0), vec3(5.0)).prop_map(|(w, v)| DualVector::new(w, v))
}

fn any_dual_quaternion(r: f64) -> impl Strategy<Value = DualQuaternion> {
    prop::array::uniform8(-r..r).prop_map(|a| {
        DualQuaternion::new(
            Quaternion::new(a[0], a[1], a[2], a[3]),
            Quaternion::new(a[4], a[5], a[6], a[7]),
        )
    })
}

// ------------------------------------------------------------------ tests --

proptest! {
    /// Eq. 13, computed literally: `qh = (1+Γ)(1−Γ)⁻¹` satisfies `qh* qh = 1`
    /// for any twistor (|p| below and above 1), and is `to_dual_quaternion`.
    #[test]
    fn eq13_cayley_transform_of_any_twistor_is_the_unit_pose_of_to_dual_quaternion(
        g in any_twistor(),
    ) {
        let gam = pure_dq(&g);
        let qh = (one() + gam) * inv(&(one() - gam));
        let scale = 1.0 + g.b.norm();
        within("eq13 qh*qh = 1", dq_dist(&(qh.conjugate() * qh), &one()), 1e-15 * 8.0 * scale)?;
        within("eq13 = to_dual_quaternion", dq_dist(&qh, &g.to_dual_quaternion()), 1e-15 * 8.0 * scale)?;
    }

    /// Γ with |p| <= 1 -> unit dual quaternion -> Γ again.
    #[test]
    fn twistor_to_dual_quaternion_and_back_is_the_identity(
        q in rotation(0.0..core::f64::consts::PI),
        r_a in vec3(10.0),
    ) {
        let g = Twistor::from_attitude_position(&q, &r_a);
        let back = Twistor::from_dual_quaternion(&g.to_dual_quaternion());
        within("Γ -> qh -> Γ", tw_dist(&back, &g), 1e-15 * 4.0 * (1.0 + g.b.norm()))?;
    }

    /// Unit qh (either sign, either hemisphere) -> Γ -> ±qh, and the twistor
    /// chosen is always the one with |p| <= 1.
    #[test]
    fn dual_quaternion_to_twistor_and_back_is_plus_or_minus_the_identity(
        q in rotation(0.0..6.2),
        r_a in vec3(10.0),
        negate in any::<bool>(),
    ) {
        let qh = DualQuaternion::from_pose(&q, &r_a);
        let qh = if negate { -qh } else { qh };
        let g = Twistor::from_dual_quaternion(&qh);
        prop_assert!(g.p.norm() <= 1.0 + 1e-15, "|p| = {} > 1", g.p.norm());
        let back = g.to_dual_quaternion();
        let d = dq_dist(&back, &qh).min(dq_dist(&back, &(-qh)));
        within("qh -> Γ -> ±qh", d, 1e-15 * 4.0 * (1.0 + r_a.norm()))?;
    }

    /// The literal eq. 6, `Γ = (qh+1)⁻¹(qh−1)` with `q_0 >= 0`, is a pure dual
    /// quaternion equal to `Twistor::from_dual_quaternion(qh)`, and its dual
    /// part is D3's `b = ¼B(p) r^A`.
    #[test]
    fn literal_eq6_is_from_dual_quaternion_and_its_dual_part_is_d3(
        q in rotation(0.0..6.2),
        r_a in vec3(10.0),
    ) {
        let qh = DualQuaternion::from_pose(&q, &r_a);
        let qh = if qh.re.w < 0.0 { -qh } else { qh };
        let lit = literal_eq6(&qh);
        let scale = 1.0 + r_a.norm();
        within("eq6 literal is pure", scalar_parts(&lit), 1e-15 * 4.0 * scale)?;
        let lit = as_twistor(&lit);
        within("eq6 literal = from_dual_quaternion",
            tw_dist(&lit, &Twistor::from_dual_quaternion(&qh)), 1e-15 * 4.0 * scale)?;
        within("eq6 literal b = ¼B(p)r^A",
            v_dist(&lit.b, &(0.25 * b_times(&lit.p, &r_a))), 1e-15 * 4.0 * scale)?;
    }

    /// (attitude, position) -> Γ -> (attitude, position), and D3:
    /// `b = ¼B(p) r^A = Π(p) r^O = Π(p)ᵀ r^A` with Π as printed in eq. 9 (so
    /// the printed eq. 8 holds transposed), for the twistor and its shadow.
    #[test]
    fn attitude_position_round_trip_and_b_is_pi_transpose_r_inner(
        q in rotation(0.0..6.2),
        r_a in vec3(10.0),
    ) {
        let g = Twistor::from_attitude_position(&q, &r_a);
        let r_o = rotate(&q, &r_a);
        let scale = 1.0 + r_a.norm();
        within("position_inner", v_dist(&g.position_inner(), &r_a), 1e-15 * 8.0 * scale)?;
        within("position_outer", v_dist(&g.position_outer(), &r_o), 1e-15 * 8.0 * scale)?;
        within("attitude", m_dist(&rotation_matrix(&g.attitude()), &rotation_matrix(&q)), 1e-14)?;
        let mut both = vec![g];
        both.extend(g.try_shadow().filter(|s| s.p.norm() < 1e3));
        for h in both {
            let pi = pi_matrix(&h.p);
            // |p|, |b| grow to ~1/|p_canonical| for the shadow.
            let s = (1.0 + h.p.norm_squared()) * (1.0 + h.b.norm() + r_a.norm());
            within("b = ¼B(p)r^A", v_dist(&h.b, &(0.25 * b_times(&h.p, &r_a))), 1e-15 * s)?;
            within("b = Π r^O", v_dist(&h.b, &(pi * r_o)), 1e-15 * s)?;
            within("b = Πᵀ r^A", v_dist(&h.b, &(pi.transpose() * r_a)), 1e-15 * s)?;
        }
    }

    /// Eq. 10: `Γ(−qh) = Γ(qh)⁻¹`, both literal, equals the closed form of
    /// eq. 12 (`try_shadow`), and the shadow encodes the same rotation matrix
    /// and the same position.
    #[test]
    fn shadow_twistor_is_the_inverse_and_the_twistor_of_minus_qh(
        q in rotation(0.3..5.9),
        r_a in vec3(10.0),
    ) {
        let qh = DualQuaternion::from_pose(&q, &r_a);
        let g_lit = literal_eq6(&qh);
        let g_neg = literal_eq6(&(-qh));
        let g_inv = inv(&g_lit);
        let g = as_twistor(&g_lit);
        let shadow = g.try_shadow().expect("the rotation angle is at least 0.3 rad");
        // The shadow's magnitude (up to ~1/|p|² for small p) sets the scale.
        let s = 1.0 + shadow.p.norm() + shadow.b.norm() + g.p.norm() + g.b.norm();
        let amp = 1.0 + shadow.p.norm_squared().max(g.p.norm_squared());
        within("Γ(−qh) is pure", scalar_parts(&g_neg), 1e-15 * s * amp)?;
        within("Γ(−qh) = Γ(qh)⁻¹", dq_dist(&g_neg, &g_inv), 1e-15 * s * amp)?;
        within("Γ(−qh) = try_shadow", tw_dist(&as_twistor(&g_neg), &shadow), 1e-15 * s * amp)?;
        within("shadow rotation", m_dist(&rotation_matrix(&shadow.attitude()), &rotation_matrix(&q)), 1e-14)?;
        let r_o = rotate(&q, &r_a);
        let sr = 1.0 + r_a.norm();
        within("shadow position_inner", v_dist(&shadow.position_inner(), &r_a), 2e-15 * sr * amp)?;
        within("shadow position_outer", v_dist(&shadow.position_outer(), &r_o), 2e-15 * sr * amp)?;
        within("shadow pose", dq_dist(&shadow.to_dual_quaternion(), &(-qh)), 2e-15 * sr * amp)?;
    }

    /// Eq. 14: for a screw of unit axis n through the point c, angle θ and
    /// translation d along the axis, the pose
    /// `qh = cos(α̂/2) + sin(α̂/2) n̂` (α̂ = θ + ε d, n̂ = n + ε c×n, dual-number
    /// functions) has twistor `Γ = tan(α̂/4) n̂`, componentwise. It is also
    /// checked that this qh is the screw: rotation by θ about n and
    /// `r^O = d n + (I − R) c`.
    #[test]
    fn eq14_twistor_is_tan_of_quarter_dual_angle_times_dual_axis(
        n in unit_axis(),
        theta in -3.1..3.1f64,
        d in -5.0..5.0f64,
        c in vec3(5.0),
    ) {
        let alpha = Dual::new(theta, d);
        let half = alpha * Dual::new(0.5, 0.0);
        let quarter = alpha * Dual::new(0.25, 0.0);
        let axis = DualVector::new(n, c.cross(&n));
        let (cos_h, sin_n) = (half.cos(), axis.dual_scale(half.sin()));
        let qh = DualQuaternion::new(
            Quaternion::new(cos_h.re, sin_n.re.x, sin_n.re.y, sin_n.re.z),
            Quaternion::new(cos_h.du, sin_n.du.x, sin_n.du.y, sin_n.du.z),
        );
        let scale = 1.0 + d.abs() + c.norm();
        within("screw qh is unit", dq_dist(&(qh.conjugate() * qh), &one()), 1e-15 * 4.0 * scale)?;
        let expected = axis.dual_scale(quarter.tan());
        let got = Twistor::from_dual_quaternion(&qh);
        within("eq14 from_dual_quaternion",
            dv_dist(&DualVector::new(got.p, got.b), &expected), 1e-15 * 4.0 * scale)?;
        within("eq14 literal eq6",
            dv_dist(&literal_eq6(&qh).vector(), &expected), 1e-15 * 4.0 * scale)?;
        // The geometry of the screw, against nalgebra's axis-angle rotation.
        let r = *Rotation3::from_axis_angle(&Unit::new_normalize(n), theta).matrix();
        within("screw rotation", m_dist(&rotation_matrix(&qh.re), &r), 1e-14)?;
        let r_o = d * n + (Matrix3::identity() - r) * c;
        within("screw translation", v_dist(&qh.position_outer(), &r_o), 1e-15 * 8.0 * scale)?;
    }

    /// D5: the closed-form eq. 15 equals the literal `¼(1+Γ)V(1−Γ)`, whose
    /// scalar parts vanish, for |p| below and above 1.
    #[test]
    fn eq15_closed_form_rate_equals_the_literal_product(
        g in any_twistor(),
        v in velocity(),
    ) {
        let gam = pure_dq(&g);
        let lit = ((one() + gam) * DualQuaternion::from_dual_vector(&v) * (one() - gam)).scale(0.25);
        let s = (1.0 + g.p.norm() + g.b.norm()).powi(2) * (1.0 + v.re.norm() + v.du.norm());
        within("eq15 literal is pure", scalar_parts(&lit), 1e-16 * s)?;
        within("eq15 closed form", tw_dist(&as_twistor(&lit), &g.rate(&v)), 2e-16 * s)?;
    }

    /// Gravity in body axes, written out for its one direction: from `p`
    /// ([`Twistor::gravity_in_body`]) it is `q* (−g ẑ) q` of the twistor's
    /// attitude, and from any quaternion, unit or not (an RK4 stage's),
    /// [`gravity_in_body`] is the polynomial [`rotate_inverse`] evaluates.
    #[test]
    fn gravity_in_body_is_the_rotated_weight(
        g in any_twistor(),
        q in (vec3(1.5), -1.5..1.5f64).prop_map(|(v, w)| Quaternion::new(w, v.x, v.y, v.z)),
    ) {
        let down = Vector3::new(0.0, 0.0, -9.81);
        within("gravity from p", v_dist(&g.gravity_in_body(9.81), &rotate_inverse(&g.attitude(), &down)), 1e-14)?;
        let s = 9.81 * (1.0 + q.norm_squared());
        within("gravity from q", v_dist(&gravity_in_body(&q, 9.81), &rotate_inverse(&q, &down)), 1e-15 * s)?;
    }

    /// D7: `error_vector()` equals the literal `((1−Γ²)⁻¹Γ)_v` (a pure dual
    /// quaternion) and `½(qh)_v`.
    #[test]
    fn error_vector_is_the_literal_product_and_half_the_pose_vector_part(
        g in any_twistor(),
    ) {
        let gam = pure_dq(&g);
        let lit = inv(&(one() - gam * gam)) * gam;
        let e = g.error_vector();
        let s = 1.0 + g.b.norm();
        within("e literal is pure", scalar_parts(&lit), 1e-15 * 4.0 * s)?;
        within("e literal", dv_dist(&lit.vector(), &e), 1e-15 * s)?;
        within("e = ½(qh)_v", dv_dist(&g.to_dual_quaternion().vector().scale(0.5), &e), 1e-15 * 4.0 * s)?;
    }

    /// D7: `error_vector_rate(V)` equals `¼(qh V)_v`, the dual-number formula
    /// `ė = Γ̇/D − 2(Γ·Γ̇)Γ/D²` (D = 1 + Γ·Γ), and a central difference of `e`
    /// along `Γ̇` (step 1e-6, tolerance 1e-7 relative).
    #[test]
    fn error_vector_rate_is_the_literal_product_the_dual_formula_and_the_derivative(
        g in any_twistor(),
        v in velocity(),
    ) {
        let e_dot = g.error_vector_rate(&v);
        let qh = g.to_dual_quaternion();
        let lit = (qh * DualQuaternion::from_dual_vector(&v)).scale(0.25).vector();
        let s = (1.0 + g.b.norm()) * (1.0 + v.re.norm() + v.du.norm());
        within("ė = ¼(qh V)_v", dv_dist(&lit, &e_dot), 4e-16 * s)?;

        let gv = DualVector::new(g.p, g.b);
        let rate = g.rate(&v);
        let gd = DualVector::new(rate.p, rate.b);
        let d_inv = (Dual::new(1.0, 0.0) + gv.dot(&gv))
            .try_inverse()
            .expect("D = 1 + |p|² + ε 2 p·b has a real part >= 1");
        let formula = gd.dual_scale(d_inv)
            - gv.dual_scale(Dual::new(2.0, 0.0) * gv.dot(&gd) * d_inv * d_inv);
        within("ė dual formula", dv_dist(&formula, &e_dot), 1e-15 * s)?;

        let h = 1e-6;
        let fd = (g.add_scaled(&rate, h).error_vector() - g.add_scaled(&rate, -h).error_vector())
            .scale(0.5 / h);
        within("ė finite difference", dv_dist(&fd, &e_dot), 1e-7)?;
    }

    /// D6: `transform_to_inner(q, r^A, X)` is the literal `qh* X qh` (a pure
    /// dual quaternion) for the unit pose `qh = from_pose(q, r^A)`.
    #[test]
    fn transform_to_inner_is_the_literal_sandwich_product(
        q in rotation(0.0..6.2),
        r_a in vec3(10.0),
        x in velocity(),
    ) {
        let qh = DualQuaternion::from_pose(&q, &r_a);
        let lit = qh.conjugate() * DualQuaternion::from_dual_vector(&x) * qh;
        let s = (1.0 + r_a.norm()) * (1.0 + x.re.norm() + x.du.norm());
        within("qh* X qh is pure", scalar_parts(&lit), 2e-15 * s)?;
        within("transform_to_inner", dv_dist(&lit.vector(), &transform_to_inner(&q, &r_a, &x)), 1e-15 * 4.0 * s)?;
    }

    /// Our product, sum, conjugate and inverse equal nalgebra's on arbitrary
    /// (non-unit) dual quaternions.
    #[test]
    fn dual_quaternion_algebra_matches_nalgebra(
        a in any_dual_quaternion(3.0),
        b in any_dual_quaternion(3.0),
    ) {
        let na_a = na::DualQuaternion::from_real_and_dual(a.re, a.du);
        let na_b = na::DualQuaternion::from_real_and_dual(b.re, b.du);
        let ours = |x: na::DualQuaternion<f64>| DualQuaternion::new(x.real, x.dual);
        within("product", dq_dist(&(a * b), &ours(na_a * na_b)), 1e-14)?;
        within("sum", dq_dist(&(a + b), &ours(na_a + na_b)), 0.0)?;
        within("conjugate", dq_dist(&a.conjugate(), &ours(na_a.conjugate())), 0.0)?;
        if a.re.norm() > 0.1 {
            let mine = inv(&a);
            let theirs = ours(na_a.try_inverse().expect("real part is not zero"));
            let s = (1.0 + a.du.norm()) / a.re.norm_squared();
            within("inverse", dq_dist(&mine, &theirs), 1e-15 * 8.0 * s)?;
            within("a a⁻¹ = 1", dq_dist(&(a * mine), &one()), 2e-15 * s * (1.0 + a.re.norm()))?;
        }
    }

    /// Our pose `q + ε ½ r^O q` is nalgebra's
    /// `UnitDualQuaternion::from_parts(r^O, q)` (nalgebra's translation is in
    /// the outer frame), equals `from_pose(q, Rᵀ r^O)`, maps points as
    /// nalgebra's isometry does, and round-trips through a twistor. The
    /// rotation vector and rotation matrix agree with nalgebra's too.
    #[test]
    fn pose_construction_matches_nalgebra_from_parts(
        q in rotation(0.0..6.2),
        r_o in vec3(10.0),
        x in vec3(10.0),
    ) {
        let unit_q = UnitQuaternion::new_unchecked(q);
        let theirs = UnitDualQuaternion::from_parts(Translation3::from(r_o), unit_q);
        let theirs_dq = theirs.dual_quaternion();
        let theirs_dq = DualQuaternion::new(theirs_dq.real, theirs_dq.dual);
        let ours = DualQuaternion::from_pose_outer(&q, &r_o);
        let s = 1.0 + r_o.norm();
        within("from_pose_outer = from_parts", dq_dist(&ours, &theirs_dq), 1e-15 * 4.0 * s)?;
        let inner = DualQuaternion::from_pose(&q, &rotate_inverse(&q, &r_o));
        within("from_pose = from_parts", dq_dist(&inner, &theirs_dq), 4e-15 * s)?;
        within("translation = position_outer",
            v_dist(&theirs.translation().vector, &ours.position_outer()), 1e-15 * 8.0 * s)?;
        let mapped = theirs.transform_point(&Point3::from(x)).coords;
        let r = rotation_matrix(&q);
        within("point map x^O = R x^A + r^O", v_dist(&mapped, &(r * x + r_o)), 4e-15 * (s + x.norm()))?;
        within("rotation matrix", m_dist(&r, unit_q.to_rotation_matrix().matrix()), 8e-15)?;
        let rv = unit_q.scaled_axis();
        let from_rv = from_rotation_vector(&rv);
        let d = max_abs((from_rv.coords - q.coords).iter().copied())
            .min(max_abs((from_rv.coords + q.coords).iter().copied()));
        within("from_rotation_vector", d, 4e-15)?;
        let g = Twistor::from_dual_quaternion(&theirs_dq);
        within("twistor position_outer", v_dist(&g.position_outer(), &r_o), 1e-15 * 8.0 * s)?;
    }
}

/// Documents the erratum of D3: the printed eq. 8, `b = Π r^A`, disagrees with
/// the literal eq. 6 by O(1) on a generic pose, while `Πᵀ r^A` agrees.
#[test]
fn printed_eq8_misses_the_literal_eq6_and_its_transpose_does_not() {
    let q = from_rotation_vector(&Vector3::new(0.7, -1.1, 0.4));
    let r_a = Vector3::new(2.0, -1.0, 3.0);
    let qh = DualQuaternion::from_pose(&q, &r_a);
    let g = as_twistor(&literal_eq6(&qh));
    let pi = pi_matrix(&g.p);
    let printed = v_dist(&(pi * r_a), &g.b);
    let transposed = v_dist(&(pi.transpose() * r_a), &g.b);
    assert!(printed > 0.1, "printed eq. 8 misses by {printed:e}");
    assert!(
        transposed < 1e-14,
        "transposed eq. 8 misses by {transposed:e}"
    );
}
