//! The same closed loop in the three formulations (MATH.md D16): over the
//! paper's 20-s scenario, with the default noise and every law, the twistor,
//! dual-quaternion and Newton-Euler loops fly the same pose to 1e-9 and
//! command the same wrench after the first 0.1 s.

use executive::config::{Config, FormulationName, LawName};
use executive::sim;
use plant::nalgebra::Vector3;

/// Per cycle: the true position [m], attitude quaternion, and applied wrench.
type Flight = Vec<(Vector3<f64>, [f64; 4], [f64; 6])>;

fn fly(law: LawName, formulation: FormulationName) -> Flight {
    let mut c = Config::default();
    c.controller.law = law;
    c.scenario.formulation = formulation;
    let s = c.scenario("<test>").expect("valid test configuration");
    assert_eq!(s.formulation, formulation.into());
    let mut flight = Vec::with_capacity(20_000);
    let r = sim::run(&s, |c| {
        let q = c.vehicle.attitude;
        flight.push((
            c.vehicle.position,
            [q.w, q.i, q.j, q.k],
            c.command.wrench.to_array(),
        ));
    });
    assert_eq!(r.outcome, executive::cycle::Outcome::Completed);
    flight
}

fn largest(a: impl Iterator<Item = f64>) -> f64 {
    a.fold(0.0, |m, x| m.max(x.abs()))
}

#[test]
fn three_formulations_fly_the_same_loop() {
    for law in LawName::ALL {
        let reference = fly(law, FormulationName::Twistor);
        assert_eq!(reference.len(), 20_000);
        for f in [
            FormulationName::DualQuaternion,
            FormulationName::NewtonEuler,
        ] {
            let other = fly(law, f);
            assert_eq!(other.len(), reference.len());
            let (mut pose, mut wrench, mut early) = (0.0f64, 0.0f64, 0.0f64);
            for (k, (a, b)) in reference.iter().zip(&other).enumerate() {
                let d_pose = (a.0 - b.0)
                    .norm()
                    .max(largest(a.1.iter().zip(&b.1).map(|(x, y)| x - y)));
                pose = pose.max(d_pose);
                let d_wrench = largest(a.2.iter().zip(&b.2).map(|(x, y)| x - y));
                if k >= 100 {
                    wrench = wrench.max(d_wrench);
                } else {
                    early = early.max(d_wrench);
                }
            }
            let who = format!("{} in {f:?}", law.as_str());
            assert!(pose < 1e-9, "{who}: pose differs by {pose:e}");
            assert!(
                wrench < 1e-8,
                "{who}: wrench after 0.1 s differs by {wrench:e}"
            );
            // Early on the reaching law is steep: looser, but still close.
            assert!(
                early < 1e-3,
                "{who}: wrench in the first 0.1 s differs by {early:e}"
            );
            // Not the same code path in disguise: the loops are not bit-equal.
            assert!(
                pose > 0.0 || wrench > 0.0,
                "{who}: bit-identical to the twistor loop"
            );
        }
    }
}
