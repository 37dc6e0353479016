//! Benchmark of the whole default scenario in one process: 20 s of flight at
//! 1 kHz (20 000 cycles of measure, relative state, FDSM, rotor allocation,
//! metrics and RK4 step) through `executive::sim::run` with a no-op observer,
//! with the default measurement noise and with noise off.
//!
//! Each run takes milliseconds, so the sample size is reduced to 20. Run with
//! `cargo bench -p executive`.
// `criterion_group!` and `criterion_main!` generate undocumented items.
#![allow(missing_docs)]

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use executive::config::{Config, NoisePreset, Scenario};
use executive::cycle::Outcome;
use executive::sim;

/// The default scenario with the given noise preset.
fn scenario(noise: NoisePreset) -> Scenario {
    let mut config = Config::default();
    config.scenario.noise = noise;
    config
        .scenario("<defaults>")
        .expect("the default configuration is valid")
}

fn bench_scenario(c: &mut Criterion) {
    let mut group = c.benchmark_group("scenario_20s");
    group.sample_size(20);
    group.measurement_time(Duration::from_secs(5));
    for (name, noise) in [
        ("noise_default", NoisePreset::Default),
        ("noise_off", NoisePreset::Off),
    ] {
        let s = scenario(noise);
        assert_eq!(s.cycles, 20_000, "the default scenario is 20 s at 1 kHz");
        let r = sim::run(&s, |_| {});
        assert_eq!(
            r.outcome,
            Outcome::Completed,
            "the default scenario completes"
        );
        group.bench_function(name, |b| b.iter(|| sim::run(black_box(&s), |_| {})));
    }
    group.finish();
}

criterion_group!(benches, bench_scenario);
criterion_main!(benches);
