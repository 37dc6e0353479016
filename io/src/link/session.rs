//! What the lockstep makes of the cycle numbers and the time blocks it
//! receives: which answers are current, and which are stale, duplicated,
//! ahead or missing; the round trip and clock offset of every exchange; and
//! how long the peer has been silent. Pure arithmetic, no clock and no I/O:
//! both ends of a link use it, and are told the time.

/// How often a host repeats a request while it waits for its answer [ns]
/// (io/PROTOCOL.md, "Repeats and strays"): the repeat recovers a frame
/// lost either way, and keeps the link alive as a `HEARTBEAT` would.
pub const REQUEST_REPEAT_NS: u64 = 100_000_000;

/// How a received message's cycle relates to the one awaited.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Arrival {
    /// The awaited cycle, answered for the first time.
    Current,
    /// The last cycle answered, again (the answer to a repeated request).
    Duplicate,
    /// An older cycle than the last answered one, or an older cycle never
    /// answered (its answer came after the host moved on).
    Stale,
    /// A later cycle than awaited: cannot be right.
    Ahead,
}

/// Counts by cause, over a run (io/PROTOCOL.md, "Link counts").
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LockstepCounts {
    /// Awaited answers that came.
    pub current: u64,
    /// Cycles asked and never answered while awaited: counted when the
    /// next awaited answer comes (the cycles between the last answered
    /// one and it).
    pub lost: u64,
    /// Answers for the last answered cycle, after its first.
    pub duplicated: u64,
    /// Answers for a cycle before the awaited one, other than the last
    /// answered.
    pub stale: u64,
    /// Answers for a cycle after the awaited one.
    pub ahead: u64,
}

/// The receiving side of a lockstep: the last cycle answered, and counts.
#[derive(Clone, Copy, Debug, Default)]
pub struct Lockstep {
    last_answered: Option<u32>,
    counts: LockstepCounts,
}

impl Lockstep {
    /// Nothing answered yet.
    #[must_use]
    pub const fn new() -> Self {
        Self {
            last_answered: None,
            counts: LockstepCounts {
                current: 0,
                lost: 0,
                duplicated: 0,
                stale: 0,
                ahead: 0,
            },
        }
    }

    /// Classifies an answer for `got` while cycle `awaited` is awaited, and
    /// counts it. An awaited answer also counts the cycles since the last
    /// answered one as lost. A second answer for the awaited cycle, once it
    /// is answered, is a duplicate.
    pub fn classify(&mut self, awaited: u32, got: u32) -> Arrival {
        let arrival = if Some(got) == self.last_answered {
            Arrival::Duplicate
        } else if got == awaited {
            Arrival::Current
        } else if got > awaited {
            Arrival::Ahead
        } else {
            Arrival::Stale
        };
        match arrival {
            Arrival::Current => {
                let since = self.last_answered.map_or(u64::from(awaited), |l| {
                    u64::from(awaited.saturating_sub(l).saturating_sub(1))
                });
                self.counts.lost += since;
                self.counts.current += 1;
                self.last_answered = Some(awaited);
            }
            Arrival::Duplicate => self.counts.duplicated += 1,
            Arrival::Stale => self.counts.stale += 1,
            Arrival::Ahead => self.counts.ahead += 1,
        }
        arrival
    }

    /// The counts so far.
    #[must_use]
    pub fn counts(&self) -> LockstepCounts {
        self.counts
    }
}

/// How long a peer has been silent, as one side sees it (io/PROTOCOL.md,
/// "Liveness": every message is a sign of life). Told how many messages
/// have been heard so far and when it is asked, it keeps when that count
/// last moved; a backlog read late counts as heard when it is read, which
/// errs towards a live peer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Liveness {
    heard: u64,
    since_ns: u64,
}

impl Liveness {
    /// `heard` messages so far, the last of them at `now_ns` (or the start
    /// of the watch).
    #[must_use]
    pub const fn new(heard: u64, now_ns: u64) -> Self {
        Self {
            heard,
            since_ns: now_ns,
        }
    }

    /// Notes `heard`, the count at `now_ns`, and returns how long the peer
    /// has been silent then [ns]: 0 when the count moved.
    pub fn silent_ns(&mut self, heard: u64, now_ns: u64) -> u64 {
        if heard != self.heard {
            self.heard = heard;
            self.since_ns = now_ns;
        }
        now_ns.saturating_sub(self.since_ns)
    }
}

/// Round trip and clock offset of one exchange, NTP-style: the host sent at
/// `t1` and received the answer at `t4` (host clock); the board received at
/// `t2` and answered at `t3` (board clock).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Exchange {
    /// `(t4 - t1) - (t3 - t2)`: the time on the link, both ways [ns].
    pub round_trip_ns: u64,
    /// `((t2 - t1) + (t3 - t4)) / 2`: board clock minus host clock [ns].
    pub offset_ns: i64,
}

impl Exchange {
    /// The exchange's figures; `None` when the times cannot be one exchange
    /// (the answer before the request, or the board's times reversed).
    #[must_use]
    pub fn measure(t1: u64, t2: u64, t3: u64, t4: u64) -> Option<Self> {
        if t4 < t1 || t3 < t2 {
            return None;
        }
        let host = t4 - t1;
        let board = t3 - t2;
        let round_trip_ns = host.checked_sub(board)?;
        let a = i128::from(t2) - i128::from(t1);
        let b = i128::from(t3) - i128::from(t4);
        let offset_ns = i64::try_from((a + b) / 2).ok()?;
        Some(Self {
            round_trip_ns,
            offset_ns,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn silence_runs_from_the_last_time_the_count_moved() {
        let mut l = Liveness::new(5, 1_000);
        assert_eq!(l.silent_ns(5, 1_000), 0);
        assert_eq!(l.silent_ns(5, 1_700), 700);
        // Something was heard: silence starts again from here.
        assert_eq!(l.silent_ns(6, 2_000), 0);
        assert_eq!(l.silent_ns(6, 2_250), 250);
        // A count that moves by many (a backlog) is one sign of life.
        assert_eq!(l.silent_ns(40, 3_000), 0);
        assert_eq!(l.silent_ns(40, 9_000), 6_000);
    }

    #[test]
    fn a_clock_asked_out_of_order_gives_no_silence_rather_than_wrapping() {
        let mut l = Liveness::new(0, 5_000);
        assert_eq!(l.silent_ns(0, 4_000), 0);
    }

    #[test]
    fn arrivals_are_classified_and_gaps_count_as_lost() {
        let mut l = Lockstep::new();
        assert_eq!(l.classify(0, 0), Arrival::Current);
        assert_eq!(l.classify(1, 0), Arrival::Duplicate);
        assert_eq!(l.classify(1, 1), Arrival::Current);
        // Cycles 2 and 3 never answered; 4 is.
        assert_eq!(l.classify(4, 2), Arrival::Stale);
        assert_eq!(l.classify(4, 5), Arrival::Ahead);
        assert_eq!(l.classify(4, 4), Arrival::Current);
        // The answer to a repeated request of cycle 4, still awaited.
        assert_eq!(l.classify(4, 4), Arrival::Duplicate);
        let c = l.counts();
        assert_eq!(
            (c.current, c.lost, c.duplicated, c.stale, c.ahead),
            (3, 2, 2, 1, 1)
        );
    }

    #[test]
    fn a_symmetric_link_gives_the_true_offset() {
        // Board clock 1000 ns ahead; 300 ns each way; 50 ns at the board.
        let (t1, offset, one_way, at_board) = (10_000u64, 1_000i64, 300u64, 50u64);
        let t2 = (t1 + one_way) as i64 + offset;
        let t3 = t2 + at_board as i64;
        let t4 = t1 + 2 * one_way + at_board;
        let e = Exchange::measure(t1, t2 as u64, t3 as u64, t4).expect("valid");
        assert_eq!(e.round_trip_ns, 600);
        assert_eq!(e.offset_ns, 1_000);
        assert_eq!(
            Exchange::measure(10, 0, 0, 5),
            None,
            "answer before request"
        );
    }
}
