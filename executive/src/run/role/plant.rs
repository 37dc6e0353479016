//! The simulated plant process: each release brings the vehicle to its
//! cycle with the wrench the executive applied over the last one, and is
//! answered with the true state (to the executive) and the measured state
//! (to the controller and the executive). No allocation per release.

use std::sync::atomic::AtomicBool;

use io::wire::{status, StateMessage};

use super::options::RoleOptions;
use super::ports::{announce, deliver, PlantPorts, PollWindow};
use crate::config::Scenario;
use crate::cycle::convert::to_wire;
use crate::cycle::PlantCore;
use crate::rt::alloc_count::{track_this_thread, SinceWarmup};
use crate::rt::Clock;
use plant::dual_quaternion::{rotate, rotate_inverse};
use plant::nalgebra::Vector3;
use plant::sensors::specific_force;
use plant::Measurement;

/// Answers releases until the run is over.
pub fn serve(
    options: &RoleOptions,
    scenario: &Scenario,
    stop: &AtomicBool,
    clock: &impl Clock,
) -> anyhow::Result<()> {
    let mut core = PlantCore::new(scenario);
    let mut ports = PlantPorts::open(options)?;
    announce("plant", options)?;

    let mut next_cycle = 0u64;
    let mut accelerometer = Accelerometer::new(&core.truth(), core.gravity(), scenario.step_s());
    let mut allocations = SinceWarmup::default();
    track_this_thread();
    let period_ns = scenario.period_ns();
    let mut woke_last = true;
    while let Some(release) = ports.next_release(next_cycle, stop)? {
        let applied = plant::DualVector::from_array(release.applied);
        core.integrate_to(release.cycle, release.status & status::FIRST != 0, &applied);
        allocations.at_cycle(release.cycle);
        let allocated = u32::try_from(allocations.allocations()).unwrap_or(u32::MAX);
        let truth = core.truth();
        let measured = core.measure(release.cycle, &truth);
        let stepped = release.status & status::FIRST == 0 && release.cycle > 0;
        let specific_force_mps2 = accelerometer.read(&truth, stepped).into();
        // Polled hops: the executive polls for both states until the window
        // after the release closes; the controller for the measured one, as
        // long as neither this release nor the last said to wake it.
        let executive_polls_until = PollWindow::answers_until(release.due_ns, release.poll_ns);
        let wake = release.status & status::WAKE != 0;
        let controller_polls_until = executive_polls_until.filter(|_| !(wake || woke_last));
        woke_last = wake;
        let answer = StateMessage {
            cycle: release.cycle,
            allocations: allocated,
            specific_force_mps2,
            wind_mps: core.wind().unwrap_or_default(),
            due_ns: release.due_ns,
            poll_ns: if wake { 0 } else { release.poll_ns },
            ..StateMessage::default()
        };
        let truth_message = StateMessage {
            status: status::TRUTH,
            sent_ns: clock.now_ns(),
            state: to_wire(&truth),
            ..answer
        };
        deliver(&mut ports.truth_out, &truth_message, executive_polls_until)?;
        // FALLBACK travels on to the controller with the measured state: the
        // wrench applied over the last cycle was the executive's fallback.
        let state_message = StateMessage {
            status: status::OK | (release.status & status::FALLBACK),
            sent_ns: clock.now_ns(),
            state: to_wire(&measured),
            ..answer
        };
        deliver(&mut ports.state_out, &state_message, controller_polls_until)?;
        next_cycle = release.cycle + 1;
        if let Some(w) = PollWindow::after(release.due_ns, release.poll_ns, period_ns) {
            clock.sleep_until(w.from_ns);
            ports.poll_next(w.until_ns);
        }
    }
    // Tell the controller the run is over, so it ends now rather than at its
    // next look at SIGTERM (a wait of up to `POLL` that every `--afap` run's
    // log would otherwise wait out).
    let last = StateMessage {
        cycle: next_cycle,
        status: status::FINAL,
        sent_ns: clock.now_ns(),
        ..StateMessage::default()
    };
    deliver(&mut ports.state_out, &last, None)?;
    Ok(())
}

/// The specific force of each cycle from consecutive true states
/// (`plant::sensors::specific_force`), for a board that reads an
/// accelerometer.
struct Accelerometer {
    velocity: Vector3<f64>,
    reading: Vector3<f64>,
    gravity: f64,
    h: f64,
}

impl Accelerometer {
    /// Before cycle 0: a vehicle held against gravity (on the ground, or at
    /// the paper's start in free space).
    fn new(truth: &Measurement, gravity: f64, h: f64) -> Self {
        Self {
            velocity: rotate(&truth.attitude, &truth.velocity),
            reading: rotate_inverse(&truth.attitude, &Vector3::new(0.0, 0.0, gravity)),
            gravity,
            h,
        }
    }

    /// The reading at `truth`: over the cycle just integrated when
    /// `stepped`, else the last reading (nothing moved).
    fn read(&mut self, truth: &Measurement, stepped: bool) -> Vector3<f64> {
        if stepped {
            self.reading = specific_force(&self.velocity, truth, self.gravity, self.h);
        }
        self.velocity = rotate(&truth.attitude, &truth.velocity);
        self.reading
    }
}
