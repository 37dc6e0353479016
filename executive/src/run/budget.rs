//! The link budget as `octohil run` applies it before a run: print what a
//! board link must carry per cycle and what it can, and refuse a rate it
//! cannot carry in lockstep, naming one that fits. The arithmetic (bytes,
//! line time, the share of the deadline) is `io::spec`'s; this is only the
//! policy: when to print, when to refuse, what to suggest.

use io::link::{Precision, Role};
use io::spec::{fitting_rate, LinkSpec, LINE_SHARE_OF_DEADLINE};

use crate::config::Scenario;

/// Prints the budget of `link` for `role` and refuses a rate above it.
/// With `enforce` false (`--afap`, `--ignore-link-budget`) it only prints.
/// An unpaced pseudo-terminal is far faster than its nominal baud, so
/// there the budget is printed, not enforced.
pub fn check(
    link: &LinkSpec,
    role: Role,
    precision: Precision,
    pace: bool,
    scenario: &Scenario,
    deadline_fraction: f64,
    enforce: bool,
) -> anyhow::Result<()> {
    if let Some(m) = link.mavlink() {
        return check_mavlink(m, scenario, enforce && !unpaced_pty(link, pace));
    }
    let Some(b) = link.budget(precision, role) else {
        eprintln!("octohil: link {link}: the CAN bit rate is the interface's; no budget computed");
        return Ok(());
    };
    let width = precision.as_str();
    let max_hz = b.max_hz(deadline_fraction);
    eprintln!(
        "octohil: link {link} ({width}): {} bytes/cycle to the board, {} back; the line carries {:.0} bytes/s each way (up to {:.0} Hz), and one exchange takes it {:.2} ms (lockstep, the line's share {:.0} % of the period: up to {:.0} Hz)",
        b.to_board,
        b.from_board,
        b.line_bytes_per_s,
        b.max_rate_hz.floor(),
        b.exchange_s * 1e3,
        LINE_SHARE_OF_DEADLINE * deadline_fraction * 100.0,
        // A limit in whole hertz is rounded down: the next one up does not
        // fit (io/PROTOCOL.md quotes these, and a test holds it to them).
        b.lockstep_max_hz(deadline_fraction).floor()
    );
    if !enforce || scenario.rate_hz <= max_hz {
        return Ok(());
    }
    if unpaced_pty(link, pace) {
        eprintln!(
            "octohil: {} Hz is more than that line would carry, but {link} is a pseudo-terminal, not held to its baud (--link-pace holds it)",
            scenario.rate_hz
        );
        return Ok(());
    }
    anyhow::bail!(
        "link {link} cannot carry {} Hz with {width} numbers in lockstep: at most {:.0} Hz. Try {}",
        scenario.rate_hz,
        max_hz.floor(),
        hint(link, role, precision, scenario, deadline_fraction, max_hz)
    )
}

/// True for a line that is not held to its nominal baud: a
/// pseudo-terminal without `--link-pace`.
fn unpaced_pty(link: &LinkSpec, pace: bool) -> bool {
    let path = match link {
        LinkSpec::Serial { path, .. } | LinkSpec::Slcan { path, .. } => path,
        LinkSpec::Mavlink(io::mavlink::MavlinkSpec::Serial { path, .. }) => path,
        _ => return false,
    };
    !pace && path.starts_with("/dev/pts/")
}

/// The MAVLink budget of a PX4 board: printed for a serial line, refused
/// when the line cannot carry a cycle's messages each way at the rate. TCP
/// and UDP have no line to budget; a USB CDC port (`ttyACM`) is not held
/// to its nominal baud, so its budget is printed and not enforced.
fn check_mavlink(
    link: &io::mavlink::MavlinkSpec,
    scenario: &Scenario,
    enforce: bool,
) -> anyhow::Result<()> {
    let Some(baud) = link.baud() else {
        eprintln!("octohil: link {link}: no line budget over a network socket");
        return Ok(());
    };
    let m = &scenario.mavlink;
    let b = crate::px4::budget::budget(baud, scenario.rate_hz, m.gps_hz, m.state_quaternion_hz);
    eprintln!(
        "octohil: link {link}: up to {} bytes/cycle to the board (HIL_SENSOR, and the shares of HIL_GPS at {} Hz, HIL_STATE_QUATERNION at {} Hz and a HEARTBEAT a second), {} back (HIL_ACTUATOR_CONTROLS); the line carries {:.0} bytes/s each way: up to {:.0} Hz",
        b.to_board, m.gps_hz, m.state_quaternion_hz, b.from_board, b.line_bytes_per_s, b.max_rate_hz
    );
    if link.is_usb_cdc() {
        eprintln!("octohil: {link} is a USB CDC port, which is not held to its nominal baud: the budget is not enforced");
        return Ok(());
    }
    if enforce && scenario.rate_hz > b.max_rate_hz {
        anyhow::bail!(
            "link {link} cannot carry {} Hz of MAVLink HIL: at most {:.0} Hz. Lower --rate or HIL_STATE_QUATERNION's rate, or raise the baud",
            scenario.rate_hz,
            b.max_rate_hz
        );
    }
    Ok(())
}

/// What would fit: f32 numbers where they help, or a lower rate with the
/// plant's step kept by more substeps.
fn hint(
    link: &LinkSpec,
    role: Role,
    precision: Precision,
    scenario: &Scenario,
    deadline_fraction: f64,
    max_hz: f64,
) -> String {
    let fits = fitting_rate(max_hz);
    let substeps_now = f64::from(scenario.plant_substeps.max(1));
    let substeps = (scenario.rate_hz / fits).ceil().max(1.0) * substeps_now;
    let lower = format!(
        "--rate {fits} --plant-substeps {substeps} (the plant keeps its step of {:.3} ms)",
        1e3 / scenario.rate_hz / substeps_now
    );
    if precision == Precision::F64 {
        if let Some(f32_budget) = link.budget(Precision::F32, role) {
            let f32_max = f32_budget.max_hz(deadline_fraction);
            if f32_max > max_hz {
                return format!(
                    "--link-precision f32 (up to {:.0} Hz), or {lower}",
                    f32_max.floor()
                );
            }
        }
    }
    lower
}
