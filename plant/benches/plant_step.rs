//! Micro-benchmarks of the plant: one RK4 step (`PlantParams::step`), the
//! rotor allocation and the measurement noise, each from a representative
//! mid-flight state.
//!
//! The state is the default scenario's true state at cycle 1000 (t = 1 s,
//! FDSM, noise off), with the wrench the controller applied there; it is
//! written out here because plant's dev-dependencies do not include the
//! executive. Run with `cargo bench -p plant`.
// `criterion_group!` and `criterion_main!` generate undocumented items.
#![allow(missing_docs)]

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use plant::disturbance::Disturbance;
use plant::dual_quaternion::rotate_inverse;
use plant::nalgebra::{Quaternion, Vector3};
use plant::rotors::{RotorModel, RotorParams};
use plant::{
    DualVector, MassProperties, Measurement, MeasurementNoise, NoiseLevels, PlantParams,
    PlantState, Twistor,
};

/// The default scenario's vehicle (Table 1): 1.282 kg, diagonal inertia, no disturbance.
fn params() -> PlantParams {
    PlantParams {
        body: MassProperties::try_diagonal(1.282, Vector3::new(4.586e-3, 4.856e-3, 8.801e-3))
            .expect("Table 1 mass properties are valid"),
        gravity: 9.81,
        disturbance: Disturbance::None,
    }
}

/// The true state of the default scenario at t = 1 s (cycle 1000, noise off).
fn mid_flight_measurement() -> Measurement {
    Measurement {
        position: Vector3::new(
            0.946_866_080_671_589_5,
            0.296_007_190_090_294_4,
            1.101_634_260_761_250_8,
        ),
        attitude: Quaternion::new(
            0.950_438_750_349_069_5,
            0.310_899_480_796_004_27,
            -0.002_700_394_569_316_314,
            0.000_634_464_218_358_719_3,
        ),
        velocity: Vector3::new(
            -0.040_956_269_997_670_38,
            0.814_961_435_159_033_4,
            0.633_325_642_631_644_5,
        ),
        angular_velocity: Vector3::new(
            0.608_521_765_341_862_8,
            0.021_883_496_078_874_35,
            -0.017_330_743_825_637_658,
        ),
    }
}

/// The plant state behind [`mid_flight_measurement`].
fn mid_flight_state() -> PlantState {
    let m = mid_flight_measurement();
    let r_b = rotate_inverse(&m.attitude, &m.position);
    PlantState {
        pose: Twistor::from_attitude_position(&m.attitude, &r_b),
        velocity: DualVector::new(m.angular_velocity, m.velocity),
    }
}

/// The saturated FDSM wrench applied at that cycle [N, N·m].
fn mid_flight_wrench() -> DualVector {
    DualVector::from_array([
        -0.247_292_173_229_902_2,
        7.394_123_240_818_442,
        10.120_292_634_224_31,
        0.000_221_259_102_968_795_64,
        -0.000_241_895_155_071_555_67,
        0.000_321_944_026_322_05,
    ])
}

fn bench_plant(c: &mut Criterion) {
    let p = params();
    let x = mid_flight_state();
    // The reconstruction must give back the recorded state.
    assert!((x.measure().position - mid_flight_measurement().position).norm() < 1e-12);
    let u = mid_flight_wrench();
    let (t, h) = (1.0, 1e-3);

    c.bench_function("plant_step_rk4", |b| {
        b.iter(|| black_box(&p).step(black_box(&x), black_box(&u), black_box(t), black_box(h)))
    });

    let rotors =
        RotorModel::try_new(RotorParams::default()).expect("default rotor parameters are valid");
    c.bench_function("rotor_allocate", |b| {
        b.iter(|| black_box(&rotors).allocate(black_box(&u)))
    });

    let truth = x.measure();
    let mut noise = MeasurementNoise::new(NoiseLevels::DEFAULT, 2025);
    c.bench_function("measurement_noise_corrupt", |b| {
        b.iter(|| noise.corrupt(black_box(&truth)))
    });
}

criterion_group!(benches, bench_plant);
criterion_main!(benches);
