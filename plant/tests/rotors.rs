//! Property tests of the rotor geometry (MATH.md D21, `plant::rotors`):
//! every wrench the rotors can make (body-z force and any torque) survives
//! `forward(inverse(w))` to rounding, and the wrench of any set of feasible
//! rotor thrusts is recovered by allocating it again.

use plant::dual::DualVector;
use plant::motors::Motors;
use plant::nalgebra::Vector3;
use plant::rotors::{RotorModel, RotorParams};
use proptest::prelude::*;

fn model() -> RotorModel {
    RotorModel::try_new(RotorParams::default()).expect("default parameters are valid")
}

/// The largest componentwise difference of two wrenches.
fn residual(a: &DualVector, b: &DualVector) -> f64 {
    (a.re - b.re).amax().max((a.du - b.du).amax())
}

proptest! {
    #[test]
    fn forward_inverts_the_allocation(
        fz in -200.0f64..200.0,
        tx in -5.0f64..5.0,
        ty in -5.0f64..5.0,
        tz in -1.0f64..1.0,
    ) {
        let m = model();
        let w = DualVector::new(Vector3::new(0.0, 0.0, fz), Vector3::new(tx, ty, tz));
        let back = m.forward(&m.inverse(&w));
        prop_assert!(residual(&w, &back) <= 1e-12 * (1.0 + fz.abs()), "{w:?} -> {back:?}");
    }

    #[test]
    fn the_wrench_of_feasible_thrusts_is_recovered(
        u in proptest::array::uniform8(0.0f64..=1.0),
    ) {
        let m = model();
        let mut motors = Motors::new(m, None).expect("no lag");
        motors.follow(&u, 0.001);
        let w = motors.wrench();
        let again = m.forward(&m.inverse(&w));
        prop_assert!(residual(&w, &again) <= 1e-11, "{w:?} -> {again:?}");
        prop_assert_eq!(w.re.x, 0.0);
        prop_assert_eq!(w.re.y, 0.0);
    }
}
