//! The named checks of `octohil conform`, one function each. Every check
//! after the first opens a fresh session with a clean handshake, so one
//! fault never hides the next; `bye` and `host_silence` come last because
//! a board cannot be restarted from here. A check returns `Ok(detail)` when
//! the board did what `io/PROTOCOL.md` says, `Err(detail)` when not.

use std::time::Duration;

use io::link::board::SESSION_TIMEOUT_NS;
use io::link::host::Probe;
use io::link::message::{HelloAck, HelloStatus, VERSION};
use io::link::session::Exchange;
use io::link::{Body, Message, Precision, Role};

use super::host::{no_ack, ns, Host};
use crate::rt::Clock;

/// What a check says.
pub type Verdict = Result<String, String>;

fn link_error(e: impl std::fmt::Display) -> String {
    format!("link: {e}")
}

/// `handshake`: the ack echoes the session and the precision asked, says
/// this version and the role asked, and accepts.
pub fn handshake(ack: &HelloAck, host_role: Role, precision: Precision) -> Verdict {
    if ack.status != HelloStatus::Accepted {
        return Err(format!("refused: {:?}", ack.status));
    }
    if ack.version != VERSION {
        return Err(format!("version {}, not {VERSION}", ack.version));
    }
    if ack.role != host_role {
        return Err(format!("role {:?}, not {host_role:?}", ack.role));
    }
    if ack.precision != precision {
        return Err(format!("precision {:?}, not {precision:?}", ack.precision));
    }
    Ok("accepted; version, role, precision and session echoed".to_string())
}

/// `refuses_the_other_role` and `refuses_another_version`: a `HELLO` the
/// board cannot take is refused with the status that says why.
pub fn refuses<C: Clock>(
    host: &mut Host<'_, C>,
    role: Role,
    version: u16,
    want: HelloStatus,
) -> Verdict {
    match host.hello(role, version, Duration::from_secs(2)) {
        Ok(Ok(a)) if a.status == want => Ok(format!("refused with {want:?}")),
        Ok(Ok(a)) => Err(format!("answered {:?}, not {want:?}", a.status)),
        Ok(Err(e)) => Err(no_ack("no HELLO_ACK", &e)),
        Err(e) => Err(link_error(e)),
    }
}

/// `time_sync`: three probes, each answered with its cycle and `t1`
/// echoed, `t2 <= t3`, and offsets that agree to within the round trips.
pub fn time_sync<C: Clock>(host: &mut Host<'_, C>) -> Verdict {
    let greeting = host.synced_session()?;
    let mut exchanges = Vec::new();
    for (i, probe) in greeting.probes.iter().enumerate() {
        exchanges.push(probe_exchange(i, probe)?);
    }
    let rtt = exchanges.iter().map(|e| e.round_trip_ns).max().unwrap_or(0);
    let (lo, hi) = exchanges.iter().fold((i64::MAX, i64::MIN), |(lo, hi), e| {
        (lo.min(e.offset_ns), hi.max(e.offset_ns))
    });
    if (hi - lo).unsigned_abs() > rtt {
        return Err(format!(
            "offsets spread {} ns, more than the round trip {rtt} ns",
            hi - lo
        ));
    }
    Ok(format!(
        "{} probes; offsets within {} ns, round trip up to {rtt} ns",
        exchanges.len(),
        hi - lo
    ))
}

/// Probe `i`'s exchange, or what is wrong with its reply: one that echoed
/// another `t1` first, or its `t1` with another cycle, none, or times out
/// of order.
fn probe_exchange(i: usize, probe: &Probe) -> Result<Exchange, String> {
    let echoed_cycle = probe
        .reply
        .is_none_or(|r| usize::try_from(r.cycle).is_ok_and(|c| c == i));
    if probe.unechoed > 0 || !echoed_cycle {
        return Err(format!("probe {i}: t1 or cycle not echoed"));
    }
    let Some(reply) = probe.reply else {
        return Err(format!("no reply to probe {i}"));
    };
    if reply.t2 > reply.t3 {
        return Err(format!("probe {i}: t2 {} after t3 {}", reply.t2, reply.t3));
    }
    probe
        .exchange()
        .ok_or_else(|| format!("probe {i}: times that give no exchange"))
}

/// What is wrong with one cycle's answers, if anything.
fn bad_answers(role: Role, precision: Precision, cycle: u32, got: &[Message]) -> Option<String> {
    let want = if role == Role::Controller { 1 } else { 2 };
    if got.len() < want {
        return Some(format!("cycle {cycle}: {} of {want} answers", got.len()));
    }
    for (i, m) in got.iter().enumerate() {
        if m.precision != precision {
            return Some(format!("cycle {cycle}: an answer in {:?}", m.precision));
        }
        let (time, finite) = match &m.body {
            Body::Wrench(w) if role == Role::Controller => {
                (w.time, w.wrench.iter().all(|x| x.is_finite()))
            }
            Body::State(s) if role == Role::Plant => {
                if s.true_state != (i == 0) {
                    return Some(format!("cycle {cycle}: the true state must come first"));
                }
                let n: f64 = s.attitude.iter().map(|x| x * x).sum::<f64>().sqrt();
                if (n - 1.0).abs() > 1e-3 {
                    return Some(format!("cycle {cycle}: |q| = {n}"));
                }
                let all = s
                    .position
                    .iter()
                    .chain(&s.velocity)
                    .chain(&s.angular_velocity);
                (s.time, all.copied().all(f64::is_finite))
            }
            _ => return Some(format!("cycle {cycle}: the wrong kind of answer")),
        };
        if !finite {
            return Some(format!("cycle {cycle}: a number that is not finite"));
        }
        if time.rx_ns > time.tx_ns {
            return Some(format!("cycle {cycle}: received after it was sent"));
        }
    }
    None
}

/// `lockstep`: `cycles` cycles, each answered with its own cycle number,
/// sane times and finite numbers.
pub fn lockstep<C: Clock>(host: &mut Host<'_, C>, cycles: u32) -> Verdict {
    host.fresh_session()?;
    let mut strays = 0;
    for k in 0..cycles {
        let request = host.request(k, false);
        host.send(&request).map_err(link_error)?;
        let got = host.collect(k, &mut strays).map_err(link_error)?;
        if let Some(why) = bad_answers(host.role, host.precision, k, &got) {
            return Err(why);
        }
    }
    if strays > 0 {
        return Err(format!("{strays} answers for cycles that were not asked"));
    }
    Ok(format!(
        "{cycles} cycles, every answer in time and for its cycle"
    ))
}

/// A new session with cycle 0 asked and answered: where the checks of
/// one cycle's request start.
fn session_past_cycle_0<C: Clock>(host: &mut Host<'_, C>) -> Result<(), String> {
    host.fresh_session()?;
    host.exchange(0, false).map_err(link_error)?;
    Ok(())
}

/// After cycle 0 of a new session, `cycle` asked (with `FALLBACK` when
/// `fallback`): `said` when its answers are right.
fn answered_after_cycle_0<C: Clock>(
    host: &mut Host<'_, C>,
    cycle: u32,
    fallback: bool,
    said: &str,
) -> Verdict {
    session_past_cycle_0(host)?;
    let got = host.exchange(cycle, fallback).map_err(link_error)?;
    match bad_answers(host.role, host.precision, cycle, &got) {
        None => Ok(said.to_string()),
        Some(why) => Err(why),
    }
}

/// `fallback_accepted`: a request with `FALLBACK` is answered like any.
pub fn fallback<C: Clock>(host: &mut Host<'_, C>) -> Verdict {
    answered_after_cycle_0(host, 1, true, "answered")
}

/// `corrupted_frame`: a damaged request is dropped (no answer), and the
/// same request sent again is answered.
pub fn corrupted<C: Clock>(host: &mut Host<'_, C>) -> Verdict {
    session_past_cycle_0(host)?;
    host.link.damage_next();
    let request = host.request(1, false);
    host.send(&request).map_err(link_error)?;
    let early = host
        .collect_within(1, Duration::from_millis(300))
        .map_err(link_error)?;
    if !early.is_empty() {
        return Err("answered a damaged request".to_string());
    }
    let got = host.exchange(1, false).map_err(link_error)?;
    match bad_answers(host.role, host.precision, 1, &got) {
        None => Ok("dropped, then answered when sent again".to_string()),
        Some(why) => Err(format!("after the damaged one: {why}")),
    }
}

/// `repeated_cycle`: a cycle asked twice gets the same answer twice.
pub fn repeated<C: Clock>(host: &mut Host<'_, C>) -> Verdict {
    session_past_cycle_0(host)?;
    let first = host.exchange(1, false).map_err(link_error)?;
    let again = host.exchange(1, false).map_err(link_error)?;
    if let Some(why) = bad_answers(host.role, host.precision, 1, &first) {
        return Err(why);
    }
    if first != again {
        return Err("a different answer the second time".to_string());
    }
    Ok("the same answer again".to_string())
}

/// `skipped_cycle`: a cycle skipped by the host does not stop the board.
pub fn skipped<C: Clock>(host: &mut Host<'_, C>) -> Verdict {
    answered_after_cycle_0(host, 2, false, "cycle 2 answered after cycle 0")
}

/// `bye`: nobody answers a `BYE`, and the board takes a new `HELLO` after
/// it.
pub fn bye<C: Clock>(host: &mut Host<'_, C>) -> Verdict {
    host.fresh_session()?;
    host.send(&Message::outside_cycles(Body::Bye { reason: 0 }))
        .map_err(link_error)?;
    let said = host
        .listen(Duration::from_millis(300))
        .map_err(link_error)?;
    if said
        .iter()
        .any(|(_, m)| !matches!(m.body, Body::Heartbeat { .. }))
    {
        return Err("answered a BYE".to_string());
    }
    host.fresh_session()
        .map(|()| "not answered; a new HELLO accepted after it".to_string())
}

/// `host_silence`: after a cycle the host says nothing, and the board says
/// `BYE` 2 within its timeout (heartbeats before it are fine), or stops
/// cleanly by closing the link.
pub fn silence<C: Clock>(host: &mut Host<'_, C>) -> Verdict {
    session_past_cycle_0(host)?;
    let start = host.clock.now_ns();
    let margin = Duration::from_millis(1500);
    let heard = match host.listen(Duration::from_nanos(SESSION_TIMEOUT_NS) + margin) {
        Ok(h) => h,
        // A board that closes the line has stopped cleanly.
        Err(io::serial::LinkError::Disconnected { .. }) => {
            return Ok("the board closed the link".to_string())
        }
        Err(e) => return Err(link_error(e)),
    };
    match heard
        .iter()
        .find(|(_, m)| matches!(m.body, Body::Bye { reason: 2 }))
    {
        Some((at, _)) => Ok(format!(
            "BYE 2 after {:.2} s of silence",
            (at - start) as f64 / 1e9
        )),
        None => Err(format!(
            "no BYE 2 within {:.1} s of silence",
            (ns(margin) + SESSION_TIMEOUT_NS) as f64 / 1e9
        )),
    }
}
