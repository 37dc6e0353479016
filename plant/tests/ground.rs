//! The ground plane with the real dynamics, in every formulation: a vehicle
//! on the ground with its motors off stays there and its accelerometer reads
//! the normal force; with thrust over its weight it lifts off; dropped, it
//! lands and stops; a touchdown at a landing's speed stays inside an IMU's
//! range at a flight board's rate.

use plant::dual_quaternion::rotate;
use plant::ground::Ground;
use plant::mass::MassProperties;
use plant::nalgebra::Vector3;
use plant::sensors::specific_force;
use plant::twistor::Twistor;
use plant::{DualVector, Formulation, PlantParams, PlantState, Vehicle};

const H: f64 = 0.001;

fn params() -> PlantParams {
    PlantParams {
        body: MassProperties::try_diagonal(1.282, Vector3::new(4.586e-3, 4.856e-3, 8.801e-3))
            .expect("Table 3's mass properties"),
        gravity: 9.81,
        disturbance: plant::disturbance::Disturbance::None,
    }
}

fn vehicle_at(formulation: Formulation, z: f64) -> Vehicle {
    let initial = PlantState {
        pose: Twistor::from_attitude_position(
            &plant::nalgebra::Quaternion::identity(),
            &Vector3::new(0.0, 0.0, z),
        ),
        velocity: DualVector::zero(),
    };
    Vehicle::new(formulation, &initial)
}

/// Flies `steps` steps under `thrust` (body z), the ground acting after each;
/// the specific force of the last step.
fn fly(v: &mut Vehicle, thrust: f64, steps: u32) -> Vector3<f64> {
    let p = params();
    let u = DualVector::new(Vector3::new(0.0, 0.0, thrust), Vector3::zeros());
    let mut f = Vector3::zeros();
    for k in 0..steps {
        let before = v.measure();
        let v_before = rotate(&before.attitude, &before.velocity);
        v.step(&p, &u, f64::from(k) * H, H);
        v.rest_on(&Ground::default(), &before, H);
        f = specific_force(&v_before, &v.measure(), p.gravity, H);
    }
    f
}

#[test]
fn at_rest_it_stays_and_feels_the_ground() {
    for formulation in Formulation::ALL {
        let mut v = vehicle_at(formulation, 0.0);
        let f = fly(&mut v, 0.0, 500);
        let m = v.measure();
        assert_eq!(m.position.z, 0.0, "{formulation}");
        assert!(
            (f - Vector3::new(0.0, 0.0, 9.81)).norm() < 1e-9,
            "{formulation}: {f}"
        );
    }
}

#[test]
fn thrust_over_weight_lifts_off() {
    for formulation in Formulation::ALL {
        let mut v = vehicle_at(formulation, 0.0);
        let f = fly(&mut v, 1.282 * 9.81 * 1.2, 1000);
        let z = v.measure().position.z;
        // 0.2 g for 1 s is 0.98 m; the gear's spring, carrying the weight at
        // the start, gives it a push of its own as it extends.
        assert!(z > 0.5 * 0.2 * 9.81 && z < 1.2, "{formulation}: {z}");
        assert!((f.z - 1.2 * 9.81).abs() < 1e-6, "{formulation}: {f}");
    }
}

#[test]
fn dropped_it_lands_and_stops() {
    for formulation in Formulation::ALL {
        let mut v = vehicle_at(formulation, 1.0);
        fly(&mut v, 0.0, 2000);
        let m = v.measure();
        // Critically damped at 25 rad/s: settled to well under a micrometre.
        assert!(m.position.z.abs() < 1e-7, "{formulation}: {}", m.position.z);
        assert!(m.velocity.norm() < 1e-6, "{formulation}: {}", m.velocity);
    }
}

/// The largest specific force of a touchdown at `speed` [m/s], stepped at
/// 250 Hz (a PX4 board's rate) with the rotors holding half the weight, and
/// the height at the end.
fn touchdown(formulation: Formulation, speed: f64) -> (f64, f64) {
    let p = params();
    let ground = Ground::default();
    let h = 1.0 / 250.0;
    let initial = PlantState {
        pose: Twistor::from_attitude_position(
            &plant::nalgebra::Quaternion::identity(),
            &Vector3::new(0.0, 0.0, ground.touch_height_m() + 0.001),
        ),
        velocity: DualVector::new(Vector3::zeros(), Vector3::new(0.0, 0.0, -speed)),
    };
    let mut v = Vehicle::new(formulation, &initial);
    let u = DualVector::new(Vector3::new(0.0, 0.0, 0.5 * 1.282 * 9.81), Vector3::zeros());
    let mut peak: f64 = 0.0;
    for k in 0..500 {
        let before = v.measure();
        let v_before = rotate(&before.attitude, &before.velocity);
        v.step(&p, &u, f64::from(k) * h, h);
        v.rest_on(&ground, &before, h);
        peak = peak.max(specific_force(&v_before, &v.measure(), p.gravity, h).norm());
    }
    (peak, v.measure().position.z)
}

#[test]
fn a_touchdown_at_landing_speeds_stays_inside_an_imus_16_g() {
    let range = 16.0 * plant::sensors::STANDARD_GRAVITY;
    for formulation in Formulation::ALL {
        for speed in [0.7, 2.0] {
            let (peak, z) = touchdown(formulation, speed);
            assert!(peak < range, "{formulation} at {speed} m/s: {peak} m/s²");
            // The landing is felt (more than the weight), and it settles
            // with the gear carrying the half the rotors do not.
            assert!(peak > 9.81, "{formulation} at {speed} m/s: {peak} m/s²");
            let half_sag = 0.5 * Ground::default().touch_height_m();
            assert!(
                (z - half_sag).abs() < 1e-6,
                "{formulation} at {speed} m/s: ends at {z} m"
            );
        }
    }
}
