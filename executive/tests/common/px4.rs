//! Helpers of the PX4 tests: a free-flight configuration, the stand-in
//! autopilot, a lockstep run against it over TCP, and the mission read
//! from a trace.

use std::io::BufRead as _;
use std::process::{Child, Stdio};

use super::{command, temp};

/// Free flight at `rate_hz` for 20 s, no ground station (a test must not
/// send to a real QGroundControl), with `extra` lines appended.
pub fn config(name: &str, rate_hz: f64, extra: &str) -> String {
    let path = temp(name);
    let text = format!(
        "[scenario]\nkind = \"free\"\nrate_hz = {rate_hz:.1}\nduration_s = 20.0\n[mavlink]\nground_station = \"\"\n{extra}"
    );
    std::fs::write(&path, text).expect("config written");
    path.display().to_string()
}

pub fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map(|a| a.port())
        .expect("a free port")
}

/// The stand-in on `link`, and the first line it printed.
pub struct StandIn {
    child: Child,
    first_line: String,
}

impl StandIn {
    pub fn start(link: &str, config: &str, extra: &[&str]) -> Self {
        Self::start_to(link, config, extra, Stdio::null())
    }

    /// [`Self::start`], its stderr (what it says of its flight) to `stderr`.
    pub fn start_to(link: &str, config: &str, extra: &[&str], stderr: Stdio) -> Self {
        let mut child = command()
            .args([
                "board",
                "--role",
                "autopilot",
                "--link",
                link,
                "--config",
                config,
            ])
            .args(extra)
            .stdout(Stdio::piped())
            .stderr(stderr)
            .spawn()
            .expect("the stand-in starts");
        let mut first_line = String::new();
        std::io::BufReader::new(child.stdout.take().expect("stdout"))
            .read_line(&mut first_line)
            .expect("the stand-in says where it is");
        Self { child, first_line }
    }

    /// A stand-in on a new pseudo-terminal, and its path.
    pub fn on_pty(config: &str, extra: &[&str]) -> (Self, String) {
        let s = Self::start("mavlink+serial:pty", config, extra);
        let path = s
            .first_line
            .trim()
            .trim_start_matches("autopilot on ")
            .to_string();
        assert!(path.starts_with("/dev/pts/"), "{:?}", s.first_line);
        (s, path)
    }
}

impl Drop for StandIn {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// `octohil run` against a stand-in started on the same TCP port; the
/// JSON and the trace. The stand-in's stderr is in `stand_in_said(name)`.
pub fn lockstep_over_tcp(
    config: &str,
    name: &str,
    stand_in: &[&str],
    run: &[&str],
) -> (serde_json::Value, String) {
    let link = format!("mavlink+tcp:127.0.0.1:{}", free_port());
    let trace = temp(&format!("{name}.csv"));
    // The stand-in keeps trying to connect until octohil listens.
    let board_link = link.clone();
    let board_config = config.to_string();
    let extra: Vec<String> = stand_in.iter().map(|s| (*s).to_string()).collect();
    let said = std::fs::File::create(temp(&format!("{name}.stand-in.txt")))
        .expect("the stand-in's stderr file");
    let board = std::thread::spawn(move || {
        let extra: Vec<&str> = extra.iter().map(String::as_str).collect();
        StandIn::start_to(&board_link, &board_config, &extra, said.into())
    });
    let out = command()
        .args([
            "run",
            "--afap",
            "--json",
            "--config",
            config,
            "--controller-link",
            &link,
        ])
        .args(["--trace", &trace.display().to_string()])
        .args(run)
        .output()
        .expect("octohil run starts");
    drop(board.join().expect("the stand-in thread"));
    let json = super::json(&out);
    (json, std::fs::read_to_string(&trace).expect("the trace"))
}

/// What the stand-in of `lockstep_over_tcp(.., name, ..)` said on stderr.
pub fn stand_in_said(name: &str) -> String {
    std::fs::read_to_string(temp(&format!("{name}.stand-in.txt"))).expect("the stand-in's stderr")
}

/// The trace's rows as (t, position, first motor command).
pub fn flight(trace: &str) -> Vec<(f64, [f64; 3], f64)> {
    let mut lines = trace.lines();
    let header: Vec<&str> = lines.next().expect("a header").split(',').collect();
    let at = |name: &str| header.iter().position(|h| *h == name).expect(name);
    let (t, x, y, z, u1) = (at("t"), at("x"), at("y"), at("z"), at("u1"));
    lines
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|s| s.parse().expect("a number")).collect();
            (v[t], [v[x], v[y], v[z]], v[u1])
        })
        .collect()
}

/// Checks the mission: up to 2 m, 3 m east, 5 s of hover within 0.1 m of
/// (3, 0, 2), back on the ground with the motors off.
pub fn assert_mission(trace: &str, rate_hz: f64) {
    let rows = flight(trace);
    let top = rows.iter().map(|r| r.1[2]).fold(f64::MIN, f64::max);
    assert!((1.95..2.1).contains(&top), "highest point {top} m");
    let mut longest = 0usize;
    let mut run = 0usize;
    for (_, p, _) in &rows {
        let d = ((p[0] - 3.0).powi(2) + p[1].powi(2) + (p[2] - 2.0).powi(2)).sqrt();
        run = if d < 0.1 { run + 1 } else { 0 };
        longest = longest.max(run);
    }
    assert!(
        longest as f64 / rate_hz >= 5.0,
        "hovered {} s within 0.1 m",
        longest as f64 / rate_hz
    );
    let (_, end, u) = rows.last().copied().expect("rows");
    assert!(
        (end[0] - 3.0).abs() < 0.1 && end[1].abs() < 0.1,
        "landed at {end:?}"
    );
    // Settled on its gear, which carries the weight at z = 0.
    assert!(
        end[2].abs() < 1e-6,
        "on the ground, not in it: {} m",
        end[2]
    );
    assert_eq!(u, 0.0, "disarmed");
}
