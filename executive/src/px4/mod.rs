//! What PX4's MAVLink HIL messages say about the vehicle, both ways, and
//! which of a board's commands answers a cycle. Pure: no clock, no I/O, no
//! allocation; the bridge process (`run/role/px4_bridge.rs`) and the
//! autopilot stand-in are the adapters around it.
//!
//! - [`messages`]: synthesized sensor samples as `HIL_SENSOR`, `HIL_GPS`
//!   and `HIL_STATE_QUATERNION`; `HIL_ACTUATOR_CONTROLS` as motor commands
//!   through the motor map; the answers to `COMMAND_LONG`;
//! - [`session`]: the sensor schedule (which message goes out at which
//!   cycle) and the command tracker (lockstep or newest-within-age, booting
//!   until the first command);
//! - [`budget`]: what the messages cost on a UART, and the highest rate;
//! - [`airframe`]: the rotor geometry as PX4's `CA_ROTORn_*` parameters.
//!
//! Must not: open a port, read a clock, or know the model's frames other
//! than through `plant::ned` and `plant::sensors`.

pub mod airframe;
pub mod budget;
pub mod messages;
pub mod session;
