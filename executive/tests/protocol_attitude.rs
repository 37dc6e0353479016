//! The worked attitude example of `io/test-vectors.json`, held to the
//! model: the quaternion a `STATE` carries is Hamilton `q_{B/I}` with
//! `v_I = R(q) v_B`, and the velocity it carries is in body axes. Checked
//! with the plant's own rotations and by flying the plant for one step, so
//! the file's words are what the code does.

use plant::dual_quaternion::{rotate, rotate_inverse, rotation_matrix};
use plant::nalgebra::{Quaternion, Vector3};
use plant::twistor::mrp_from_quaternion;
use plant::{
    disturbance::Disturbance, DualVector, Formulation, MassProperties, PlantParams, PlantState,
    Vehicle,
};
use serde_json::Value;

fn v3(v: &Value) -> Vector3<f64> {
    let a: Vec<f64> = v
        .as_array()
        .expect("array")
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect();
    Vector3::new(a[0], a[1], a[2])
}

#[test]
fn the_vectors_attitude_example_is_what_the_model_does() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../io/test-vectors.json");
    let file: Value =
        serde_json::from_str(&std::fs::read_to_string(path).expect("vectors")).expect("json");
    let a = &file["attitude"];
    let q: Vec<f64> = a["q_wxyz"]
        .as_array()
        .expect("q")
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect();
    let q = Quaternion::new(q[0], q[1], q[2], q[3]);
    let (v_b, v_i) = (v3(&a["velocity_body_mps"]), v3(&a["velocity_inertial_mps"]));
    assert!((rotate(&q, &v_b) - v_i).norm() < 1e-15, "v_I = R v_B");
    assert!(
        (rotate_inverse(&q, &v_i) - v_b).norm() < 1e-15,
        "v_B = R^T v_I"
    );
    let r = rotation_matrix(&q);
    for (i, row) in a["R_rows"].as_array().expect("rows").iter().enumerate() {
        let row = v3(row);
        for j in 0..3 {
            assert!((r[(i, j)] - row[j]).abs() < 1e-15, "R[{i}][{j}]");
        }
    }
    // Flown: a vehicle at that attitude, moving at v_B in body axes, with
    // no force and no gravity, moves along v_I in the inertial frame.
    let mut initial = PlantState::at_rest(&mrp_from_quaternion(&q), &Vector3::zeros());
    initial.velocity = DualVector::new(Vector3::zeros(), v_b);
    let params = PlantParams {
        body: MassProperties::try_diagonal(1.0, Vector3::new(0.01, 0.01, 0.02)).expect("body"),
        gravity: 0.0,
        disturbance: Disturbance::None,
    };
    for formulation in [
        Formulation::Twistor,
        Formulation::DualQuaternion,
        Formulation::NewtonEuler,
    ] {
        let mut vehicle = Vehicle::new(formulation, &initial);
        let h = 1e-3;
        vehicle.step(&params, &DualVector::zero(), 0.0, h);
        let m = vehicle.measure();
        assert!(
            (m.position - v_i * h).norm() < 1e-12,
            "{formulation:?}: moved {:?}",
            m.position
        );
        assert!((m.velocity - v_b).norm() < 1e-12, "the state carries v_B");
    }
}
