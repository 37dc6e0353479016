//! The project's own Table 1: the twistor, dual-quaternion and Newton-Euler
//! formulations of the same loop, side by side in one run:
//! `cargo bench -p executive --bench formulations`.
//!
//! 1. criterion: one plant RK4 step, one controller update (relative state
//!    and FDSM) and the whole 20-s scenario, in each formulation, from the
//!    default scenario's state at t = 1 s;
//! 2. then the table, measured again interleaved (every round times each
//!    formulation in turn, so drift on this shared VM hits all three alike):
//!    medians of the per-step costs and of the 20-s scenario, as ratios to
//!    the twistor; heap allocations per step (counted, each formulation);
//!    the bytes of state each carries and of the rate it integrates; and
//!    the peak resident memory of a whole `octohil sim` run in each (a fresh
//!    process per formulation).
//!
//! `FORMULATION_BENCH_ROUNDS` sets the rounds of the table (default 31).
#![allow(missing_docs)]

use std::hint::black_box;
use std::process::Command;
use std::time::{Duration, Instant};

use controller::{DesiredState, Formulation, RelativeState};
use criterion::Criterion;
use executive::bench::stats::median;
use executive::config::{Config, FormulationName, NoisePreset, Scenario};
use executive::rt::alloc_count::{count as allocations, track_this_thread, CountingAllocator};
use executive::sim;
use plant::dynamics::dual_quaternion::{DualQuaternionRate, DualQuaternionState};
use plant::dynamics::newton_euler::{NewtonEulerRate, NewtonEulerState};
use plant::{DualVector, Measurement, PlantParams, PlantRate, PlantState, RigidBody};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

fn name_of(f: Formulation) -> FormulationName {
    match f {
        Formulation::Twistor => FormulationName::Twistor,
        Formulation::DualQuaternion => FormulationName::DualQuaternion,
        Formulation::NewtonEuler => FormulationName::NewtonEuler,
    }
}

fn scenario(f: Formulation, noise: NoisePreset) -> Scenario {
    let mut c = Config::default();
    c.scenario.formulation = name_of(f);
    c.scenario.noise = noise;
    c.scenario("<bench>")
        .expect("the default configuration is valid")
}

/// What one cycle at t = 1 s of the default scenario works on.
struct MidFlight {
    scenario: Scenario,
    truth: Measurement,
    measured: Measurement,
    desired: DesiredState,
    wrench: DualVector,
}

fn mid_flight() -> MidFlight {
    let s = scenario(Formulation::Twistor, NoisePreset::Default);
    let mut at = None;
    sim::run(&s, |c| {
        if c.k == 1000 {
            at = Some((c.measured, c.command.wrench));
        }
    });
    let (measured, wrench) = at.expect("cycle 1000 ran");
    // The noise-free state at that cycle: the same run with noise off is
    // close enough to stand for it, and it is a state the loop visits.
    let quiet = scenario(Formulation::Twistor, NoisePreset::Off);
    let mut truth = None;
    sim::run(&quiet, |c| {
        if c.k == 1000 {
            truth = Some(c.measured);
        }
    });
    MidFlight {
        desired: s.trajectory.at(1.0),
        scenario: s,
        truth: truth.expect("cycle 1000 ran"),
        measured,
        wrench,
    }
}

/// One plant step in the formulation of `S`.
fn plant_step<S: RigidBody>(x: &S, p: &PlantParams, u: &DualVector) -> S {
    black_box(x).step(black_box(p), black_box(u), black_box(1.0), black_box(1e-3))
}

fn controller_update(f: Formulation, m: &MidFlight) -> DualVector {
    let mut c = m.scenario.controller;
    let x = RelativeState::in_formulation(f, black_box(&m.measured), black_box(&m.desired));
    c.command(&x).wrench
}

fn criterion_benches(c: &mut Criterion, m: &MidFlight) {
    let p = m.scenario.plant;
    let tw = PlantState::from_measurement(&m.truth);
    let dq = DualQuaternionState::from_measurement(&m.truth);
    let ne = NewtonEulerState::from_measurement(&m.truth);
    let mut g = c.benchmark_group("formulation_plant_step");
    g.bench_function("twistor", |b| b.iter(|| plant_step(&tw, &p, &m.wrench)));
    g.bench_function("dual-quaternion", |b| {
        b.iter(|| plant_step(&dq, &p, &m.wrench))
    });
    g.bench_function("newton-euler", |b| {
        b.iter(|| plant_step(&ne, &p, &m.wrench))
    });
    g.finish();

    let mut g = c.benchmark_group("formulation_controller_fdsm");
    for f in Formulation::ALL {
        g.bench_function(f.as_str(), |b| b.iter(|| controller_update(f, m)));
    }
    g.finish();

    let mut g = c.benchmark_group("formulation_scenario_20s");
    g.sample_size(20);
    g.measurement_time(Duration::from_secs(5));
    for f in Formulation::ALL {
        let s = scenario(f, NoisePreset::Default);
        g.bench_function(f.as_str(), |b| b.iter(|| sim::run(black_box(&s), |_| {})));
    }
    g.finish();
}

/// Nanoseconds per call of `f`, over `n` calls.
fn per_call(n: u32, mut f: impl FnMut()) -> f64 {
    let start = Instant::now();
    for _ in 0..n {
        f();
    }
    start.elapsed().as_secs_f64() * 1e9 / f64::from(n)
}

/// Allocations per step over 20 000 plant steps and controller updates.
fn allocations_per_step(f: Formulation, m: &MidFlight) -> f64 {
    let s = &m.scenario;
    let mut x = plant::Vehicle::new(f, &s.initial);
    let mut c = s.controller;
    track_this_thread();
    let before = allocations();
    for k in 0..20_000u32 {
        let t = f64::from(k) * 1e-3;
        let r = RelativeState::in_formulation(f, &x.measure(), &s.trajectory.at(t));
        let u = c.command(&r).wrench;
        x.step(&s.plant, &u, t, 1e-3);
    }
    black_box(x);
    (allocations() - before) as f64 / 20_000.0
}

/// Peak resident memory [KiB] of a fresh `octohil sim` process.
fn peak_rss_kib(f: Formulation) -> Option<u64> {
    let out = Command::new(env!("CARGO_BIN_EXE_octohil"))
        .args(["sim", "--json", "--formulation", f.as_str()])
        .output()
        .ok()?;
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).ok()?;
    v["peak_rss_kib"].as_u64()
}

struct Row {
    plant_ns: f64,
    controller_ns: f64,
    scenario_ms: f64,
    allocations: f64,
    state_bytes: usize,
    rate_bytes: usize,
    rss_kib: Option<u64>,
}

fn table(m: &MidFlight) {
    let rounds: usize = std::env::var("FORMULATION_BENCH_ROUNDS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(31)
        .max(1);
    let p = m.scenario.plant;
    let tw = PlantState::from_measurement(&m.truth);
    let dq = DualQuaternionState::from_measurement(&m.truth);
    let ne = NewtonEulerState::from_measurement(&m.truth);
    let scenarios = Formulation::ALL.map(|f| scenario(f, NoisePreset::Default));
    let mut samples = [
        [Vec::new(), Vec::new(), Vec::new()],
        [Vec::new(), Vec::new(), Vec::new()],
        [Vec::new(), Vec::new(), Vec::new()],
    ];
    for _ in 0..rounds {
        for (i, f) in Formulation::ALL.into_iter().enumerate() {
            let plant = match f {
                Formulation::Twistor => per_call(100_000, || {
                    black_box(plant_step(&tw, &p, &m.wrench));
                }),
                Formulation::DualQuaternion => per_call(100_000, || {
                    black_box(plant_step(&dq, &p, &m.wrench));
                }),
                Formulation::NewtonEuler => per_call(100_000, || {
                    black_box(plant_step(&ne, &p, &m.wrench));
                }),
            };
            let control = per_call(100_000, || {
                black_box(controller_update(f, m));
            });
            let start = Instant::now();
            black_box(sim::run(&scenarios[i], |_| {}));
            samples[i][0].push(plant);
            samples[i][1].push(control);
            samples[i][2].push(start.elapsed().as_secs_f64() * 1e3);
        }
    }
    let rows: Vec<Row> = Formulation::ALL
        .into_iter()
        .zip(samples)
        .map(|(f, [pl, co, sc])| Row {
            // `rounds` >= 1, so every list holds a sample.
            plant_ns: median(&pl).unwrap_or(f64::NAN),
            controller_ns: median(&co).unwrap_or(f64::NAN),
            scenario_ms: median(&sc).unwrap_or(f64::NAN),
            allocations: allocations_per_step(f, m),
            state_bytes: plant::Vehicle::state_bytes(f),
            rate_bytes: match f {
                Formulation::Twistor => size_of::<PlantRate>(),
                Formulation::DualQuaternion => size_of::<DualQuaternionRate>(),
                Formulation::NewtonEuler => size_of::<NewtonEulerRate>(),
            },
            rss_kib: peak_rss_kib(f),
        })
        .collect();
    let base = &rows[0];
    let ratio = |a: f64, b: f64| {
        if b > 0.0 {
            format!("{:.2}", a / b)
        } else {
            "null".into()
        }
    };
    println!("\n## Table 1, this project's (medians of {rounds} interleaved rounds; ratios to the twistor)\n");
    println!("| formulation | plant RK4 step (ns) | controller: relative state + FDSM (ns) | 20-s scenario (ms) | allocations per step | state (bytes) | rate integrated (bytes) | peak RSS of `octohil sim` (KiB) |");
    println!("|---|---|---|---|---|---|---|---|");
    for (f, r) in Formulation::ALL.into_iter().zip(&rows) {
        let rss = r.rss_kib.map_or("n/a".to_string(), |k| k.to_string());
        let rss_ratio = match (r.rss_kib, base.rss_kib) {
            (Some(a), Some(b)) => ratio(a as f64, b as f64),
            _ => "null".into(),
        };
        println!(
            "| {} | {:.1} ({}x) | {:.1} ({}x) | {:.2} ({}x) | {} | {} ({}x) | {} ({}x) | {} ({}x) |",
            f.as_str(),
            r.plant_ns,
            ratio(r.plant_ns, base.plant_ns),
            r.controller_ns,
            ratio(r.controller_ns, base.controller_ns),
            r.scenario_ms,
            ratio(r.scenario_ms, base.scenario_ms),
            r.allocations,
            r.state_bytes,
            ratio(r.state_bytes as f64, base.state_bytes as f64),
            r.rate_bytes,
            ratio(r.rate_bytes as f64, base.rate_bytes as f64),
            rss,
            rss_ratio,
        );
    }
}

fn main() {
    let m = mid_flight();
    let mut c = Criterion::default().configure_from_args();
    criterion_benches(&mut c, &m);
    c.final_summary();
    // `--list` only lists; everything else ends with the table.
    if !std::env::args().any(|a| a == "--list") {
        table(&m);
    }
}
