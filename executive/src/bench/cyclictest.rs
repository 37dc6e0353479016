//! cyclictest (Debian's rt-tests): the host's own wake-up latency, with the
//! executive's priority, CPU and period, read from its histogram.

use std::process::Command;
use std::time::Duration;

use super::measure::{output_within, MeasureError, PRIORITY};
use super::stats::{from_histogram, Figures};

/// Histogram buckets [µs] asked of cyclictest (1 µs each); later wake-ups
/// are counted as overflows, which land in one bucket just above.
pub const HISTOGRAM_US: u64 = 20_000;

/// How to get cyclictest where it is missing.
pub use super::measure::INSTALL_HINT;

/// True when `cyclictest` can be started.
#[must_use]
pub fn available() -> bool {
    Command::new("cyclictest").arg("--help").output().is_ok()
}

/// Checks that cyclictest is there. The bench installs nothing (a product
/// binary that runs a package manager surprises whoever runs it): the error
/// says what is missing and how to get it, and `.ci/run` installs it.
pub fn ensure() -> Result<(), MeasureError> {
    if available() {
        Ok(())
    } else {
        Err(MeasureError::NoCyclictest)
    }
}

/// Parses the output of `cyclictest -q -h N`: the histogram lines
/// (`bucket count [count...]`, one count per thread), `# Histogram
/// Overflows:` and `# Max Latencies:`. Late means above `period_us / 2`.
pub fn parse(text: &str, period_us: u64) -> Result<Figures, MeasureError> {
    let bad = |detail: String| MeasureError::Output {
        what: "cyclictest".to_string(),
        detail,
    };
    let numbers = |rest: &str| -> Result<Vec<u64>, MeasureError> {
        rest.split_whitespace()
            .map(|s| {
                s.parse::<u64>()
                    .map_err(|e| bad(format!("not a number {s:?}: {e}")))
            })
            .collect()
    };
    let mut hist = Vec::new();
    let mut overflow = 0;
    let mut max: Option<u64> = None;
    for line in text.lines() {
        if let Some(rest) = line.strip_prefix("# Histogram Overflows:") {
            overflow = numbers(rest)?.iter().sum();
        } else if let Some(rest) = line.strip_prefix("# Max Latencies:") {
            max = numbers(rest)?.into_iter().max();
        } else if !line.starts_with('#') && !line.trim().is_empty() {
            let mut fields = line.split_whitespace().map(str::parse::<u64>);
            if let (Some(Ok(us)), counts) = (fields.next(), fields) {
                let counts: Result<Vec<u64>, _> = counts.collect();
                if let Ok(counts) = counts {
                    hist.push((us, counts.iter().sum::<u64>()));
                }
            }
        }
    }
    if hist.is_empty() {
        return Err(bad("no histogram in its output".to_string()));
    }
    let top = hist.iter().map(|&(us, _)| us).max().unwrap_or(0);
    hist.push((top + 1, overflow));
    let mut f = from_histogram(&hist, Some(period_us / 2));
    // The true maximum, beyond the histogram's range too.
    if let Some(m) = max {
        f.max_us = Some(m as f64);
    }
    Ok(f)
}

/// Runs cyclictest for `loops` wake-ups at `period_us` on `cpu`, at the
/// executive's priority, with memory locked.
pub fn measure(period_us: u64, loops: u64, cpu: usize) -> Result<Figures, MeasureError> {
    let mut cmd = Command::new("cyclictest");
    cmd.args(["-m", "-q", "-p", &PRIORITY.to_string()])
        .args(["-a", &cpu.to_string()])
        .args(["-i", &period_us.to_string()])
        .args(["-l", &loops.max(1).to_string()])
        .args(["-h", &HISTOGRAM_US.to_string()]);
    let expected = Duration::from_micros(period_us.saturating_mul(loops.max(1)));
    let out = output_within(
        &mut cmd,
        "cyclictest",
        expected
            .saturating_mul(3)
            .saturating_add(Duration::from_secs(30)),
    )?;
    parse(&String::from_utf8_lossy(&out.stdout), period_us)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `cyclictest -m -p 80 -a 1 -i 1000 -l 200 -h 20 -q`, captured on the
    /// development VM (one thread; most wake-ups beyond 20 us overflowed).
    const SAMPLE: &str = "# /dev/cpu_dma_latency set to 0us
# Histogram
000000 000000
000001 000000
000002 000000
000003 000000
000004 000000
000005 000000
000006 000000
000007 000000
000008 000000
000009 000000
000010 000000
000011 000000
000012 000000
000013 000000
000014 000000
000015 000000
000016 000001
000017 000000
000018 000001
000019 000000
# Total: 000000002
# Min Latencies: 00016
# Avg Latencies: 00047
# Max Latencies: 00104
# Histogram Overflows: 00198
# Histogram Overflow at cycle number:
# Thread 0: 00000 00001 00002 00003 00004 00005 00006 00007 00008 00010 00011 00012 00013 00014 00015 00016 00017 00018 00019 00020 # 00178 others
";

    #[test]
    fn parses_a_captured_histogram_with_overflows() {
        let f = parse(SAMPLE, 1000).expect("parses");
        assert_eq!(f.count, 200, "2 in the histogram, 198 overflows");
        // The overflows sit just above the histogram: at 20 us (within
        // HdrHistogram's 0.1 %).
        let near = |v: Option<f64>, want: f64| v.is_some_and(|v| v >= want && v <= want * 1.001);
        assert!(near(f.p50_us, 20.0), "{:?}", f.p50_us);
        assert!(near(f.p99_us, 20.0), "{:?}", f.p99_us);
        assert_eq!(f.max_us, Some(104.0), "from # Max Latencies");
        assert_eq!(f.late_share, Some(0.0), "none above 500 us");
    }

    #[test]
    fn late_share_counts_wakeups_above_half_the_period() {
        let text = "# Histogram\n000005 000089\n000006 000010\n000060 000001\n# Max Latencies: 00060\n# Histogram Overflows: 00000\n";
        let f = parse(text, 100).expect("parses");
        assert_eq!(f.count, 100);
        let near = |v: Option<f64>, want: f64| v.is_some_and(|v| v >= want && v <= want * 1.001);
        assert!(near(f.p50_us, 5.0), "{:?}", f.p50_us);
        assert!(near(f.p90_us, 6.0), "{:?}", f.p90_us);
        assert!(near(f.p99_us, 6.0), "{:?}", f.p99_us);
        assert!(near(f.max_us, 60.0), "{:?}", f.max_us);
        assert_eq!(f.late_share, Some(0.01));
        // Two threads: counts add up.
        let two = parse(
            "000001 000002 000003\n# Histogram Overflows: 00001 00001\n",
            100,
        )
        .expect("parses");
        assert_eq!(two.count, 7);
        assert_eq!(
            two.late_share,
            Some(0.0),
            "overflows at 2 us are not > 50 us"
        );
    }

    #[test]
    fn output_without_a_histogram_is_an_error() {
        assert!(parse("", 1000).is_err());
        assert!(parse("# Max Latencies: 00010\n", 1000).is_err());
        assert!(parse("# Histogram\n000001 000001\n# Max Latencies: x\n", 1000).is_err());
    }
}
