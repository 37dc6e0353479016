//! The MAVLink bridge's per-cycle arithmetic allocates nothing: sensor
//! synthesis, the HIL messages, MAVLink 2 framing on the stack, scanning
//! and decoding from the scanner's own buffer, the command tracker, the
//! actuator stage with a motor lag, and the ground contact.
//!
//! The bridge process reports its own cycle thread's allocations in every
//! run (`run --json`'s `allocations.controller`, asserted 0 by the PX4
//! tests); this binary checks the same path by itself, under the executive's
//! counting allocator, without processes or sockets. It is the only test in
//! its binary so that nothing else allocates while it counts.

mod common;

use std::hint::black_box;

use executive::config::{Config, ScenarioKind};
use executive::cycle::{Actuation, Actuator};
use executive::px4::messages::{self, controls, motors, sensor_time_usec};
use executive::px4::session::{CommandTracker, Mode, Schedule};
use executive::rt::alloc_count::{count as allocations, CountingAllocator};
use io::mavlink::common::{MavModeFlag, HIL_ACTUATOR_CONTROLS_DATA};
use io::mavlink::frame::{write_v2, Scanned, Scanner, MAX_FRAME};
use io::mavlink::{MavHeader, MavMessage};
use plant::ground::Ground;
use plant::motors::Motors;
use plant::nalgebra::Vector3;
use plant::sensors::Sensors;
use plant::Vehicle;

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

#[test]
fn the_mavlink_cycle_path_allocates_nothing() {
    common::count_this_threads_allocations();

    let mut config = Config::default();
    config.scenario.kind = ScenarioKind::Free;
    config.rotors.motor_time_constant_s = Some(0.02);
    let s = config.scenario("<test>").expect("valid");
    let mut sensors = Sensors::new(s.mavlink.sensors, 3);
    let mut schedule = Schedule::new(s.rate_hz, 10.0, s.rate_hz);
    let mut tracker = CommandTracker::new(Mode::Lockstep);
    let mut actuator = Actuator::new(
        Motors::new(s.rotors, s.motor_time_constant_s).expect("valid lag"),
        s.step_s(),
    );
    let mut vehicle = Vehicle::new(s.formulation, &s.initial);
    let ground = s.ground.unwrap_or(Ground::default());
    let mut scanner = Scanner::new();
    let mut frame = [0u8; MAX_FRAME];
    let header = MavHeader {
        system_id: 1,
        component_id: 1,
        sequence: 0,
    };

    let mut cycle = |k: u64| {
        let truth = vehicle.measure();
        let force = Vector3::new(0.0, 0.0, 9.81);
        let t_us = sensor_time_usec(k, s.rate_hz);
        let out = [
            messages::hil_sensor(t_us, &sensors.imu(&truth, &force)),
            messages::hil_gps(t_us, &sensors.gps(&truth)),
            messages::hil_state_quaternion(t_us, &sensors.ground_truth(&truth, &force)),
        ];
        for m in &out {
            let n = write_v2(&mut frame, header, m);
            scanner.push(&frame[..n]);
        }
        black_box(schedule.due(k));
        black_box(schedule.set_interval(115, 5000.0));
        // The board's answer, framed and scanned back.
        let mut c = HIL_ACTUATOR_CONTROLS_DATA {
            time_usec: t_us,
            mode: MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED,
            ..Default::default()
        };
        c.controls[..8].fill(0.4);
        let n = write_v2(&mut frame, header, &MavMessage::HIL_ACTUATOR_CONTROLS(c));
        scanner.push(&frame[..n]);
        let mut u = [0.0; 8];
        while let Some(found) = scanner.next_frame() {
            if let Scanned::Frame(f) = found {
                if let Some(m) = f.decode() {
                    if let Some(c) = controls(&m) {
                        u = motors(&c, &s.mavlink.motor_map);
                        tracker.take(k, t_us, k, &c, u);
                    }
                }
            }
        }
        black_box(tracker.answer(k));
        let applied = actuator.apply(&Actuation::Motors(u), &Default::default());
        let before = vehicle.measure();
        vehicle.step(&s.plant, &applied.wrench, k as f64 / s.rate_hz, s.step_s());
        vehicle.rest_on(&ground, &before, s.step_s());
    };
    for k in 0..10 {
        cycle(k);
    }
    let start = allocations();
    for k in 10..2010 {
        cycle(k);
    }
    assert_eq!(allocations() - start, 0, "allocations in 2000 cycles");
}
