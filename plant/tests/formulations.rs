//! One RK4 step of the twistor, dual-quaternion and Newton-Euler plants from
//! the same physical state under the same wrench lands on the same state, for
//! any attitude, position, velocity and wrench (property test): the three
//! differ only by the integrator's truncation error. RK4's local error is of
//! order `(h|ω|)^5 / 5!` times the lever arm: at h = 1 ms, |ω| up to 14 rad/s
//! and 17 m from the origin that is under 1e-10, the bound asserted (and a
//! tenth of the 1e-9 the closed loops are held to).

use plant::disturbance::Disturbance;
use plant::dual_quaternion::from_rotation_vector;
use plant::dynamics::dual_quaternion::DualQuaternionState;
use plant::dynamics::newton_euler::NewtonEulerState;
use plant::nalgebra::Vector3;
use plant::{DualVector, MassProperties, Measurement, PlantParams, PlantState, RigidBody};
use proptest::prelude::*;

fn vector(range: f64) -> impl Strategy<Value = Vector3<f64>> {
    prop::array::uniform3(-range..range).prop_map(Vector3::from)
}

fn gap(a: &Measurement, b: &Measurement) -> f64 {
    [
        (a.position - b.position).norm(),
        (a.attitude.coords - b.attitude.coords).norm(),
        (a.velocity - b.velocity).norm(),
        (a.angular_velocity - b.angular_velocity).norm(),
    ]
    .into_iter()
    .fold(0.0, f64::max)
}

proptest! {
    #[test]
    fn one_step_lands_on_the_same_state_in_every_formulation(
        rotation in vector(3.1),
        position in vector(10.0),
        velocity in vector(5.0),
        angular_velocity in vector(8.0),
        force in vector(50.0),
        torque in vector(1.0),
    ) {
        let q = from_rotation_vector(&rotation);
        let start = Measurement {
            position,
            attitude: if q.w < 0.0 { -q } else { q },
            velocity,
            angular_velocity,
        };
        let params = PlantParams {
            body: MassProperties::try_diagonal(1.282, Vector3::new(4.586e-3, 4.856e-3, 8.801e-3))
                .expect("valid body"),
            gravity: 9.81,
            disturbance: Disturbance::Constant(DualVector::from_array([0.1, -0.2, 0.3, 0.01, 0.0, -0.01])),
        };
        let u = DualVector::new(force, torque);
        let (t, h) = (0.5, 1e-3);
        let twistor = PlantState::from_measurement(&start).step(&params, &u, t, h).measure();
        let dual = DualQuaternionState::from_measurement(&start).step(&params, &u, t, h).measure();
        let apart = NewtonEulerState::from_measurement(&start).step(&params, &u, t, h).measure();
        prop_assert!(gap(&twistor, &dual) < 1e-10, "dual quaternion: {:e}", gap(&twistor, &dual));
        prop_assert!(gap(&twistor, &apart) < 1e-10, "Newton-Euler: {:e}", gap(&twistor, &apart));
        // And the step moved the vehicle: the check is not of a state against itself.
        prop_assert!(gap(&twistor, &start) > 1e-6);
    }
}
