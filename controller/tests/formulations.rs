//! The three formulations of the relative state give the same numbers to
//! rounding, for any measured and desired state (property test), including
//! relative attitudes past half a turn, where the hemisphere flip applies.

use controller::{Formulation, HelixTrajectory, RelativeState};
use plant::dual_quaternion::from_rotation_vector;
use plant::nalgebra::Vector3;
use plant::{DualVector, Measurement};
use proptest::prelude::*;

fn vector(range: f64) -> impl Strategy<Value = Vector3<f64>> {
    prop::array::uniform3(-range..range).prop_map(Vector3::from)
}

fn largest_difference(a: &DualVector, b: &DualVector) -> f64 {
    (*a - *b).to_array().iter().fold(0.0, |m, x| m.max(x.abs()))
}

proptest! {
    #[test]
    fn every_formulation_forms_the_same_relative_state(
        rotation in vector(3.1),
        position in vector(5.0),
        velocity in vector(4.0),
        angular_velocity in vector(6.0),
        t in 0.0..20.0f64,
    ) {
        let measured = Measurement {
            position,
            attitude: {
                let q = from_rotation_vector(&rotation);
                if q.w < 0.0 { -q } else { q }
            },
            velocity,
            angular_velocity,
        };
        let desired = HelixTrajectory::default().at(t);
        let reference = RelativeState::new(&measured, &desired);
        for f in [Formulation::DualQuaternion, Formulation::NewtonEuler] {
            let x = RelativeState::in_formulation(f, &measured, &desired);
            let pairs = [
                ("e", &x.error, &reference.error),
                ("ė", &x.error_rate, &reference.error_rate),
                ("V_BD", &x.velocity, &reference.velocity),
                ("V_DI", &x.desired_velocity, &reference.desired_velocity),
                ("V̇_DI", &x.desired_acceleration, &reference.desired_acceleration),
            ];
            for (name, a, b) in pairs {
                let d = largest_difference(a, b);
                prop_assert!(d < 1e-12, "{f} {name}: {d:e}");
            }
            let g = x.pose.twistor();
            let g0 = reference.pose.twistor();
            prop_assert!((g.p - g0.p).norm() < 1e-12 && (g.b - g0.b).norm() < 1e-11, "{f} pose");
        }
    }
}
