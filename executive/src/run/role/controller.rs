//! The simulated controller process: each measured state is answered with
//! the control law's wrench, through an emulated link's delay line when
//! one is asked for, and with a fault injected at one cycle when the
//! supervision tests ask for it. No allocation per state.

use std::sync::atomic::AtomicBool;
use std::time::Duration;

use io::wire::{status, WrenchMessage};

use super::options::{FaultKind, RoleOptions};
use super::ports::{announce, deliver, ControllerPorts, PollWindow};
use crate::config::Scenario;
use crate::cycle::convert::from_wire;
use crate::cycle::emulation::DelayLine;
use crate::cycle::ControllerCore;
use crate::rt::alloc_count::{track_this_thread, SinceWarmup};
use crate::rt::Clock;

/// Answers states until the run is over.
pub fn serve(
    options: &RoleOptions,
    scenario: &Scenario,
    stop: &AtomicBool,
    clock: &impl Clock,
) -> anyhow::Result<()> {
    let mut core = ControllerCore::new(scenario);
    let mut ports = ControllerPorts::open(options, scenario)?;
    announce("controller", options)?;

    let mut delay_line = options.emulation.map(DelayLine::new);
    let mut allocations = SinceWarmup::default();
    track_this_thread();
    let period_ns = scenario.period_ns();
    while let Some(state) = ports.next_state(stop)? {
        let received_ns = clock.now_ns();
        allocations.at_cycle(state.cycle);
        let measured = from_wire(&state.state);
        let mut command = core.update(state.cycle, &measured);
        let mut status_bits = status::EXTENDED;
        if let Some(line) = delay_line.as_mut() {
            match line.pass(state.cycle, command) {
                Some(old) => command = old,
                None => status_bits |= status::NO_WRENCH,
            }
        }
        let mut message = WrenchMessage {
            cycle: state.cycle,
            status: status_bits,
            allocations: u32::try_from(allocations.allocations()).unwrap_or(u32::MAX),
            state_received_ns: received_ns,
            sent_ns: 0,
            wrench: command.wrench.to_array(),
            unsaturated: command.unsaturated.to_array(),
            surface: command.surface.to_array(),
            ..WrenchMessage::default()
        };
        if message.wrench != message.unsaturated {
            message.status |= status::SATURATED;
        }
        if !state.state.is_finite() {
            message.status |= status::NON_FINITE_INPUT;
        }
        if let Some(f) = options.fault.filter(|f| f.cycle == state.cycle) {
            inject(f.kind, &mut message)?;
        }
        message.sent_ns = clock.now_ns();
        // Polled hops: the executive polls for the answer until the window
        // after the release closes; the next state is due a period on.
        let executive_polls_until = PollWindow::answers_until(state.due_ns, state.poll_ns);
        deliver(&mut ports.wrench_out, &message, executive_polls_until)?;
        if let Some(w) = PollWindow::after(state.due_ns, state.poll_ns, period_ns) {
            clock.sleep_until(w.from_ns);
            ports.poll_next(w.until_ns);
        }
    }
    Ok(())
}

/// Makes this cycle's answer misbehave as the test asked.
fn inject(kind: FaultKind, message: &mut WrenchMessage) -> anyhow::Result<()> {
    match kind {
        FaultKind::Nan => message.wrench[0] = f64::NAN,
        FaultKind::OutOfLimit => message.wrench[0] = 1e9,
        FaultKind::Sleep(ms) => std::thread::sleep(Duration::from_millis(ms)),
        FaultKind::Exit => std::process::exit(3),
        FaultKind::Kill => nix::sys::signal::raise(nix::sys::signal::Signal::SIGKILL)?,
    }
    Ok(())
}
