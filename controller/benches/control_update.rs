//! Micro-benchmarks of the controller: one update (`Controller::command`) of
//! each law (FDSM, LSM, FSM, PD) and the relative state (`RelativeState::new`)
//! they all read.
//!
//! The measurement is what the controller received in the default scenario
//! at cycle 1000 (t = 1 s, FDSM, default noise), against the default helix
//! at that time; it is written out here because controller's
//! dev-dependencies do not include the executive. Run with
//! `cargo bench -p controller`.
// `criterion_group!` and `criterion_main!` generate undocumented items.
#![allow(missing_docs)]

use std::hint::black_box;

use controller::{
    ControlModel, Controller, Fdsm, Fsm, HelixTrajectory, Law, Limits, Lsm, Pd, RelativeState,
};
use criterion::{criterion_group, criterion_main, Criterion};
use plant::nalgebra::{Quaternion, Vector3};
use plant::{MassProperties, Measurement};

/// The measurement the controller received at t = 1 s in the default scenario.
fn mid_flight_measurement() -> Measurement {
    Measurement {
        position: Vector3::new(
            0.946_247_158_727_172_9,
            0.295_724_581_441_315_75,
            1.100_899_520_070_716_1,
        ),
        attitude: Quaternion::new(
            0.950_644_734_061_408_4,
            0.310_267_107_039_841_34,
            -0.002_842_694_905_931_333,
            0.000_911_578_912_511_815_8,
        ),
        velocity: Vector3::new(
            -0.041_068_315_596_084_815,
            0.813_080_879_832_934_3,
            0.633_284_734_725_648,
        ),
        angular_velocity: Vector3::new(
            0.607_004_682_248_756_6,
            0.020_655_278_843_269_974,
            -0.016_010_404_546_383_233,
        ),
    }
}

/// The default scenario's controller model (Table 1) and limits (Table 3) with `law`.
fn controller(law: Law) -> Controller {
    Controller {
        law,
        model: ControlModel {
            body: MassProperties::try_diagonal(1.282, Vector3::new(4.586e-3, 4.856e-3, 8.801e-3))
                .expect("Table 1 mass properties are valid"),
            gravity: 9.81,
        },
        limits: Limits::default(),
    }
}

fn bench_controller(c: &mut Criterion) {
    let measured = mid_flight_measurement();
    let desired = HelixTrajectory::default().at(1.0);

    c.bench_function("relative_state_new", |b| {
        b.iter(|| RelativeState::new(black_box(&measured), black_box(&desired)))
    });

    let x = RelativeState::new(&measured, &desired);
    let laws = [
        ("fdsm", Law::Fdsm(Fdsm::default())),
        ("lsm", Law::Lsm(Lsm::default())),
        ("fsm", Law::Fsm(Fsm::default())),
        ("pd", Law::Pd(Pd::default())),
    ];
    for (name, law) in laws {
        let mut ctrl = controller(law);
        assert!(
            ctrl.command(&x).wrench.is_finite(),
            "{name} gives a finite wrench"
        );
        c.bench_function(&format!("{name}_command"), |b| {
            b.iter(|| black_box(&mut ctrl).command(black_box(&x)))
        });
    }

    // What the loop does per cycle on the controller side: relative state + FDSM.
    let mut fdsm = controller(Law::Fdsm(Fdsm::default()));
    c.bench_function("relative_state_plus_fdsm_command", |b| {
        b.iter(|| {
            let x = RelativeState::new(black_box(&measured), black_box(&desired));
            black_box(&mut fdsm).command(&x)
        })
    });
}

criterion_group!(benches, bench_controller);
criterion_main!(benches);
