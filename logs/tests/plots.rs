//! The seven plots exist, decode as PNG and are not blank, for one log and
//! for several overlaid, with and without timing.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

mod common;

use common::temp;
use logs::plots::{write_all, Labelled, FILES};
use logs::{CycleLog, CycleTiming, LogOptions, LogSink, Pose, RunLog};

/// A log of a decaying, spiralling run of `n` cycles.
fn log(name: &str, mode: &str, n: u64, gain: f64) -> RunLog {
    let path = temp(name);
    let info = common::run_info("fdsm", "off", mode, n);
    let sink =
        LogSink::create(&path, &info, BTreeMap::new(), &LogOptions::default()).expect("create");
    for k in 0..n {
        let t = k as f64 / 1000.0;
        let e = (-gain * t).exp();
        let circle = |z: f64| Pose {
            position: [t.cos(), t.sin(), z],
            attitude: [1.0, 0.0, 0.0, 0.0],
        };
        sink.push_waiting(&CycleLog {
            cycle: k,
            position_error: [e, -0.5 * e, 0.3 * e],
            attitude_error: [0.1 * e, 0.0, -0.1 * e],
            wrench: [e, 2.0 * e, 12.0 + e, 0.01 * e, -0.01 * e, 0.0],
            axis_thrust: [3.0 + e, 3.0 - e, 3.0, 3.0 + 0.5 * e],
            vehicle: circle(0.5 * t + e),
            desired: circle(0.5 * t),
            timing: CycleTiming {
                wakeup_ns: Some(20_000 + (k % 97) * 300),
                cycle_ns: Some(60_000 + (k % 89) * 500),
                round_trip_ns: Some(40_000 + (k % 83) * 400),
                ..CycleTiming::default()
            },
            ..CycleLog::default()
        });
    }
    sink.finish(Vec::new()).expect("finish");
    RunLog::read(&path).expect("read")
}

/// Pixels of exactly `rgb`.
fn count_colour(path: &Path, rgb: (u8, u8, u8)) -> usize {
    let (_, _, _, _, pixels) = decode(path);
    pixels.iter().filter(|p| **p == rgb).count()
}

/// (width, height, share of pixels that are not white, distinct colours).
fn inspect(path: &Path) -> (u32, u32, f64, usize) {
    let (w, h, ink, colours, _) = decode(path);
    (w, h, ink, colours)
}

#[allow(clippy::type_complexity)]
fn decode(path: &Path) -> (u32, u32, f64, usize, Vec<(u8, u8, u8)>) {
    let file = std::fs::File::open(path).expect("png exists");
    let mut decoder = png::Decoder::new(std::io::BufReader::new(file));
    decoder.set_transformations(png::Transformations::EXPAND);
    let mut reader = decoder.read_info().expect("png header");
    let mut buf = vec![0; reader.output_buffer_size()];
    let frame = reader.next_frame(&mut buf).expect("png decodes");
    let channels = frame.color_type.samples();
    let pixels = &buf[..frame.buffer_size()];
    let rgb: Vec<(u8, u8, u8)> = pixels
        .chunks(channels)
        .map(|px| (px[0], px[1], px[2]))
        .collect();
    let colours: BTreeSet<_> = rgb.iter().copied().collect();
    let ink = rgb.iter().filter(|p| **p != (255, 255, 255)).count();
    let total = f64::from(frame.width * frame.height);
    (
        frame.width,
        frame.height,
        ink as f64 / total,
        colours.len(),
        rgb,
    )
}

fn assert_drawn(paths: &[PathBuf]) {
    assert_eq!(paths.len(), FILES.len());
    for p in paths {
        let (w, h, ink, colours) = inspect(p);
        assert!(w >= 800 && h >= 600, "{}: {w}x{h}", p.display());
        assert!(
            ink > 0.02,
            "{}: only {:.3} of it is drawn",
            p.display(),
            ink
        );
        assert!(colours >= 3, "{}: {colours} colours", p.display());
    }
}

#[test]
fn one_log_gives_seven_drawn_pngs() {
    let run = log("one.mcap", "realtime", 3000, 3.0);
    let dir = temp("one");
    let paths = write_all(
        &dir,
        &[Labelled {
            label: "FDSM",
            log: &run,
        }],
    )
    .expect("plots");
    assert_drawn(&paths);
}

#[test]
fn several_logs_overlay_and_a_log_without_timing_still_gets_its_latency_figure() {
    let a = log("a.mcap", "realtime", 2000, 3.0);
    let b = log("b.mcap", "sim", 2500, 1.0);
    let dir = temp("overlay");
    // The second log's colour (the plots' second line colour).
    let second = (214, 39, 40);
    let one = write_all(
        &dir,
        &[Labelled {
            label: "A",
            log: &a,
        }],
    )
    .expect("plots");
    assert_eq!(count_colour(&one[1], second), 0);
    let both = write_all(
        &dir,
        &[
            Labelled {
                label: "A",
                log: &a,
            },
            Labelled {
                label: "B",
                log: &b,
            },
        ],
    )
    .expect("plots");
    assert_drawn(&both);
    // The second run's lines are in every time figure.
    for p in &both[1..6] {
        assert!(
            count_colour(p, second) > 500,
            "{}: no second run",
            p.display()
        );
    }
    let sim_only = write_all(
        &temp("sim"),
        &[Labelled {
            label: "B",
            log: &b,
        }],
    )
    .expect("plots");
    assert_drawn(&sim_only);
}
