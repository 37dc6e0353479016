//! Closed-loop behaviour of the paper's scenario: every controller converges,
//! the literal cosh reading settles on its predicted offset or diverges where
//! MATH.md D10 says it must, and bad states and wrenches are caught.

use controller::{CoshTerm, Law};
use executive::config::{Config, CoshReading, LawName, NoisePreset, Scenario};
use executive::cycle::{Divergence, Outcome};
use executive::sim;

fn scenario(edit: impl FnOnce(&mut Config)) -> Scenario {
    let mut c = Config::default();
    edit(&mut c);
    c.scenario("<test>").expect("valid test configuration")
}

#[test]
fn every_controller_converges_with_and_without_noise() {
    for law in LawName::ALL {
        for noise in [NoisePreset::Off, NoisePreset::Default] {
            let s = scenario(|c| {
                c.controller.law = law;
                c.scenario.noise = noise;
            });
            let r = sim::run(&s, |_| {});
            let who = format!("{} with noise {}", law.as_str(), noise.as_str());
            assert_eq!(r.outcome, Outcome::Completed, "{who}");
            let p = &r.metrics.position;
            let st = p
                .settling_time_s
                .unwrap_or_else(|| panic!("{who} never settles"));
            assert!(st < 2.0, "{who}: position settles at {st} s");
            let sse = p.steady_state_error_m.expect("a 20 s run has a tail");
            assert!(sse < 1e-3, "{who}: steady-state error {sse} m");
            let att = r.metrics.attitude.steady_state_error.expect("tail");
            assert!(att < 1e-3, "{who}: attitude steady-state error {att}");
        }
    }
}

#[test]
fn noise_free_fdsm_matches_math_md_d8() {
    let r = sim::run(&scenario(|c| c.scenario.noise = NoisePreset::Off), |_| {});
    let st = r.metrics.position.settling_time_s.expect("settles");
    let afv = r.metrics.position.force_variance_sum;
    // D8: ST 0.83 s and AFV 184.2 with c = 4 (the paper: 0.79 s, 183.83).
    assert!((st - 0.83).abs() < 0.01, "settling time {st}");
    assert!((afv - 184.2).abs() < 0.5, "force variance sum {afv}");
    // Table 4: no overshoot (ours crosses by well under a micrometre).
    assert!(
        r.metrics.position.overshoot_m < 1e-5,
        "{}",
        r.metrics.position.overshoot_m
    );
}

#[test]
fn surface_gain_one_is_four_times_slower_on_the_surface() {
    let r = sim::run(
        &scenario(|c| {
            c.scenario.noise = NoisePreset::Off;
            c.controller.fdsm.surface_gain = 1.0;
        }),
        |_| {},
    );
    // D8: c = 1 gives 3.19 s.
    let st = r.metrics.position.settling_time_s.expect("settles");
    assert!((st - 3.19).abs() < 0.05, "settling time {st}");
}

#[test]
fn literal_cosh_settles_on_the_predicted_offset() {
    let s = scenario(|c| {
        c.scenario.noise = NoisePreset::Off;
        c.controller.fdsm.cosh = CoshReading::Literal;
    });
    let Law::Fdsm(gains) = s.controller.law else {
        panic!("the scenario runs FDSM");
    };
    assert_eq!(gains.cosh, CoshTerm::Literal);
    let mut last_surface = [0.0; 6];
    let r = sim::run(&s, |c| last_surface = c.command.surface.to_array());
    assert_eq!(r.outcome, Outcome::Completed);
    // D10: k2 tanh(a s*) = -k3 cosh(b s*), s* ≈ -atanh(k3/k2)/a.
    let predicted = -(gains.k3 / gains.k2).atanh() / gains.a;
    for (i, s) in last_surface.iter().enumerate() {
        // The cosh(b s*) factor moves s* by < 1e-4 for b = 0.1; the tracking
        // transients are long gone at t = 20 s.
        assert!(
            (s - predicted).abs() < 2e-4,
            "s[{i}] = {s}, predicted {predicted}"
        );
    }
    let sse = r.metrics.position.steady_state_error_m.expect("tail");
    assert!(sse > 1e-3, "the offset shows in the position error: {sse}");
}

#[test]
fn literal_cosh_with_k2_not_above_k3_diverges_and_says_so() {
    let s = scenario(|c| {
        c.controller.fdsm.cosh = CoshReading::Literal;
        c.controller.fdsm.k2 = 10.0;
        c.controller.fdsm.k3 = 10.0;
    });
    let r = sim::run(&s, |_| {});
    match r.outcome {
        Outcome::Diverged { cycle, why } => {
            assert!(cycle > 0 && cycle < s.cycles, "cycle {cycle}");
            assert!(
                matches!(why, Divergence::TooFar(d) if d > 1000.0),
                "{why:?}"
            );
            assert_eq!(r.cycles_run, cycle);
            assert_eq!(r.metrics.position.settling_time_s, None);
        }
        other => panic!("k2 = k3 with the literal cosh term must diverge, got {other:?}"),
    }
}

#[test]
fn a_non_finite_state_is_caught_at_the_first_cycle() {
    let mut s = scenario(|_| {});
    s.initial.velocity.du.x = f64::NAN;
    let r = sim::run(&s, |_| panic!("no cycle may be recorded"));
    assert_eq!(
        r.outcome,
        Outcome::Diverged {
            cycle: 0,
            why: Divergence::NonFiniteState
        }
    );
}

#[test]
fn a_non_finite_wrench_is_caught_before_it_is_applied() {
    let mut s = scenario(|_| {});
    if let Law::Fdsm(g) = &mut s.controller.law {
        g.k2 = f64::NAN;
    }
    let mut recorded = 0;
    let r = sim::run(&s, |_| recorded += 1);
    assert_eq!(recorded, 0);
    assert_eq!(
        r.outcome,
        Outcome::Diverged {
            cycle: 0,
            why: Divergence::NonFiniteWrench
        }
    );
}

#[test]
fn the_shadow_switch_keeps_the_converged_loop_finite() {
    // D4b: the desired attitude passes 180° at t = 5 s and 15 s; with the
    // loop converged, q_D* q_B ≈ ±1 there. A missing hemisphere guard turns
    // the run to NaN at that moment.
    let s = scenario(|c| c.scenario.noise = NoisePreset::Off);
    let mut largest_p = 0.0f64;
    let r = sim::run(&s, |c| {
        if c.t > 4.9 && c.t < 5.1 {
            largest_p = largest_p.max(c.attitude_error.norm());
        }
    });
    assert_eq!(r.outcome, Outcome::Completed);
    assert!(largest_p < 1e-6, "relative MRP {largest_p} near t = 5 s");
}
