//! The fault schedule as the plant meets it (pure): which rotors make less
//! thrust, which wind blows, at each cycle, and the wrench the vehicle
//! feels for it (MATH.md D25, D26).
//!
//! A rotor fault acts where the thrusts are: here, on the paper's 6-D
//! wrench through the allocation, when the loop applies a wrench; in the
//! executive's actuator ([`super::actuation`]), on each rotor's thrust,
//! when a motor-level board commands the rotors. The wind acts here for
//! both, through the drag on the air-relative velocity: in a run whose
//! schedule has a wind fault the drag acts from the start, in still air
//! until the wind does. A run without faults has no [`PlantFaults`] at all
//! and integrates exactly as before. Allocates only when built.

use plant::environment::{Drag, RotorHealth, Wind};
use plant::nalgebra::Vector3;
use plant::rotors::RotorModel;
use plant::{DualVector, Measurement};

use crate::config::{Fault, FaultEffect, Scenario, ScenarioKind};

/// The rotors' health at `cycle` under `faults`: the product of the
/// efficiencies of the rotor faults acting then.
#[must_use]
pub fn rotor_health(faults: &[Fault], cycle: u64) -> RotorHealth {
    let mut h = RotorHealth::default();
    for f in faults.iter().filter(|f| f.acts_at(cycle)) {
        if let FaultEffect::Rotor { rotor, efficiency } = f.effect {
            h.efficiency[rotor] *= efficiency;
        }
    }
    h
}

/// What an event says when a fault starts (`true`) or ends at a cycle:
/// which rotor, or the wind (its figures are in the run's `faults`).
/// Static, so recording it never allocates.
#[must_use]
pub fn edge_detail(f: &Fault, starts: bool) -> &'static str {
    const FAILS: [&str; 8] = [
        "rotor 1 loses thrust",
        "rotor 2 loses thrust",
        "rotor 3 loses thrust",
        "rotor 4 loses thrust",
        "rotor 5 loses thrust",
        "rotor 6 loses thrust",
        "rotor 7 loses thrust",
        "rotor 8 loses thrust",
    ];
    const MENDS: [&str; 8] = [
        "rotor 1 is whole again",
        "rotor 2 is whole again",
        "rotor 3 is whole again",
        "rotor 4 is whole again",
        "rotor 5 is whole again",
        "rotor 6 is whole again",
        "rotor 7 is whole again",
        "rotor 8 is whole again",
    ];
    match (f.effect, starts) {
        (FaultEffect::Rotor { rotor, .. }, true) => FAILS[rotor % 8],
        (FaultEffect::Rotor { rotor, .. }, false) => MENDS[rotor % 8],
        (
            FaultEffect::Wind {
                turbulence: None, ..
            },
            true,
        ) => "the wind rises",
        (FaultEffect::Wind { .. }, true) => "the wind rises, turbulent",
        (FaultEffect::Wind { .. }, false) => "the wind drops",
    }
}

/// The faults that start (`true`) or end at `cycle`, in schedule order.
pub fn edges(faults: &[Fault], cycle: u64) -> impl Iterator<Item = (&Fault, bool)> {
    faults.iter().flat_map(move |f| {
        let start = (f.started_cycle == cycle).then_some((f, true));
        let end = (f.ended_cycle == Some(cycle)).then_some((f, false));
        start.into_iter().chain(end)
    })
}

/// What the schedule does to the plant of one run.
#[derive(Clone, Debug)]
pub struct PlantFaults {
    faults: Vec<Fault>,
    /// One wind a wind fault, in schedule order, its gusts seeded apart.
    winds: Vec<(usize, Wind)>,
    drag: Drag,
    /// The allocation, when the loop applies the paper's wrench.
    wrench_level: Option<RotorModel>,
}

impl PlantFaults {
    /// The scenario's schedule; `None` when it has no fault.
    #[must_use]
    pub fn new(s: &Scenario) -> Option<Self> {
        if s.faults.is_empty() {
            return None;
        }
        let winds = s
            .faults
            .iter()
            .enumerate()
            .filter_map(|(i, f)| match f.effect {
                FaultEffect::Wind {
                    velocity,
                    turbulence,
                } => Some((i, Wind::new(velocity, turbulence, s.seed ^ (i as u64 + 1)))),
                FaultEffect::Rotor { .. } => None,
            })
            .collect();
        Some(Self {
            faults: s.faults.clone(),
            winds,
            drag: s.drag,
            wrench_level: (s.kind == ScenarioKind::Paper).then_some(s.rotors),
        })
    }

    /// The wrench felt over a step of `h` from `state` in cycle `cycle`,
    /// when `applied` is applied: less a failed rotor's share (wrench
    /// level), plus the drag of the wind acting then (the newest acting
    /// wind fault; still air between them).
    pub fn felt(
        &mut self,
        cycle: u64,
        applied: &DualVector,
        state: &Measurement,
        h: f64,
    ) -> DualVector {
        let mut w = match &self.wrench_level {
            Some(model) => rotor_health(&self.faults, cycle).wrench(model, applied),
            None => *applied,
        };
        if self.winds.is_empty() {
            return w;
        }
        let velocity = plant::dual_quaternion::rotate(&state.attitude, &state.velocity);
        let mut air = Vector3::zeros();
        for (i, wind) in &mut self.winds {
            if self.faults[*i].acts_at(cycle) {
                air = wind.step(h, state.position.z, &velocity);
            }
        }
        let relative = plant::dual_quaternion::rotate_inverse(&state.attitude, &(velocity - air));
        w.re += self.drag.force(&relative);
        w
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;

    fn scenario(faults: &str) -> Scenario {
        let text = format!("[scenario]\nduration_s = 10.0\n{faults}");
        Config::parse(&text, "<test>")
            .and_then(|c| c.scenario("<test>"))
            .expect("a valid schedule")
    }

    #[test]
    fn no_schedule_no_faults() {
        assert!(PlantFaults::new(&scenario("")).is_none());
    }

    #[test]
    fn a_rotor_fault_acts_over_its_cycles_only() {
        let s = scenario(
            "[[faults]]\nkind = \"rotor\"\nat_s = 2.0\nuntil_s = 3.0\nrotor = 3\nefficiency = 0.0\n",
        );
        let f = &s.faults[0];
        assert_eq!((f.started_cycle, f.ended_cycle), (2000, Some(3000)));
        assert!(rotor_health(&s.faults, 1999).healthy());
        assert_eq!(rotor_health(&s.faults, 2000).efficiency[2], 0.0);
        assert_eq!(rotor_health(&s.faults, 2999).efficiency[2], 0.0);
        assert!(rotor_health(&s.faults, 3000).healthy());
        let mut p = PlantFaults::new(&s).expect("a fault");
        let state = s.initial.measure();
        let w = DualVector::new(Vector3::new(0.0, 0.0, 12.6), Vector3::zeros());
        assert_eq!(p.felt(1999, &w, &state, 0.001), w);
        assert!(p.felt(2000, &w, &state, 0.001).re.z < 12.6 * 0.9);
    }

    #[test]
    fn a_wind_pushes_the_vehicle_downwind_through_the_drag() {
        let s =
            scenario("[[faults]]\nkind = \"wind\"\nat_s = 1.0\nvelocity_mps = [3.0, 0.0, 0.0]\n");
        let mut p = PlantFaults::new(&s).expect("a fault");
        let mut state = s.initial.measure();
        state.velocity = Vector3::zeros();
        // Level, so the per-axis drag is along the wind.
        state.attitude = plant::nalgebra::Quaternion::identity();
        let zero = DualVector::zero();
        // Still air before it, and at rest: nothing.
        assert_eq!(p.felt(999, &zero, &state, 0.001), zero);
        let f =
            plant::dual_quaternion::rotate(&state.attitude, &p.felt(1000, &zero, &state, 0.001).re);
        assert!(f.x > 0.0 && f.y.abs() < 1e-12 && f.z.abs() < 1e-12, "{f}");
    }

    #[test]
    fn bad_schedules_name_the_key() {
        let bad = |faults: &str, key: &str| {
            let text = format!("[scenario]\nduration_s = 10.0\n{faults}");
            let e = Config::parse(&text, "<test>")
                .expect_err(faults)
                .to_string();
            assert!(e.contains(key), "{e}");
        };
        bad(
            "[[faults]]\nkind = \"rotor\"\nat_s = 1.0\nrotor = 9\nefficiency = 0.0\n",
            "faults[0].rotor",
        );
        bad(
            "[[faults]]\nkind = \"rotor\"\nat_s = 1.0\nrotor = 2\nefficiency = 1.5\n",
            "faults[0].efficiency",
        );
        bad("[[faults]]\nkind = \"rotor\"\nat_s = 2.0\nuntil_s = 1.0\nrotor = 2\nefficiency = 0.5\n", "faults[0].until_s");
        bad(
            "[[faults]]\nkind = \"wind\"\nat_s = 1.0\n",
            "faults[0].velocity_mps",
        );
        bad(
            "[[faults]]\nkind = \"wind\"\nat_s = 1.0\nvelocity_mps = [1.0, 0.0, 0.0]\nrotor = 1\n",
            "faults[0].rotor",
        );
        bad("[[faults]]\nkind = \"sensor\"\nat_s = 1.0\n", "sensor");
    }
}
