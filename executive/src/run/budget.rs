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
        b.max_rate_hz,
        b.exchange_s * 1e3,
        LINE_SHARE_OF_DEADLINE * deadline_fraction * 100.0,
        b.lockstep_max_hz(deadline_fraction)
    );
    if !enforce || scenario.rate_hz <= max_hz {
        return Ok(());
    }
    let pty = matches!(link, LinkSpec::Serial { path, .. } | LinkSpec::Slcan { path, .. } if path.starts_with("/dev/pts/"));
    if pty && !pace {
        eprintln!(
            "octohil: {} Hz is more than that line would carry, but {link} is a pseudo-terminal, not held to its baud (--link-pace holds it)",
            scenario.rate_hz
        );
        return Ok(());
    }
    anyhow::bail!(
        "link {link} cannot carry {} Hz with {width} numbers in lockstep: at most {max_hz:.0} Hz. Try {}",
        scenario.rate_hz,
        hint(link, role, precision, scenario, deadline_fraction, max_hz)
    )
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
                return format!("--link-precision f32 (up to {f32_max:.0} Hz), or {lower}");
            }
        }
    }
    lower
}
