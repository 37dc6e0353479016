//! The cycle arbiter: the executive's decision of each cycle, as a pure
//! value. Given what arrived from the controller side (one or more answers,
//! each with the cycle it answers and the generation of the process that
//! sent it), it says which command is applied over the cycle and what
//! happened: accepted, or late, non-finite or out of limit, and then the
//! policy's fallback; answers thrown away as stale, ahead of the cycle or
//! from a dead generation; consecutive misses against `stop_after`; the
//! events to report.
//!
//! It reads no clock, does no I/O and never allocates: whoever waits for
//! answers (the executive's loop, a board bridge, a test) tells it what
//! came and when the waiting is over. It is generic over the command: the
//! six-axis wrench of the paper, or a board's motor commands, through
//! [`CommandRules`].
//!
//! **Which answer counts.** An answer to cycle `k` from cycle `j <= k` is
//! usable while `k - j <= max_age_cycles`; among usable answers the newest
//! wins. Lockstep (the wrench loop) has `max_age_cycles = 0`: only the
//! answer to this very cycle. A command stream that answers when it can
//! ("newest command wins, within an age limit") sets a larger age.

use logs::CycleStatus;

use crate::config::Policy;

/// What the arbiter needs to know of a command type.
pub trait CommandRules {
    /// The command applied over a cycle.
    type Command: Copy;
    /// No NaN or infinity in what would be applied.
    fn is_finite(&self, command: &Self::Command) -> bool;
    /// Within the vehicle's limits.
    fn admits(&self, command: &Self::Command) -> bool;
    /// `held` as the executive applies it in a fallback: within the limits,
    /// and marked as the executive's own (no controller internals).
    fn as_fallback(&self, held: &Self::Command) -> Self::Command;
}

/// The arbiter's settings for a run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ArbiterSettings {
    /// What a cycle without an acceptable answer gets.
    pub policy: Policy,
    /// How many cycles old an answer may be and still apply (0: lockstep).
    pub max_age_cycles: u64,
    /// Stop after this many consecutive misses; 0 never.
    pub stop_after: u64,
}

/// How an answer stands against the current cycle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Arrival {
    /// The answer to this cycle: the wait can end.
    Current,
    /// Older than this cycle but within the age limit: usable.
    Recent,
    /// Older than the age limit: thrown away (`stale`).
    Stale,
    /// For a cycle not yet released: thrown away (`out_of_order`).
    Ahead,
    /// From a controller process that is no longer the live one.
    DeadGeneration,
}

/// Why the controller's answer was not applied.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Rejection {
    /// No usable answer by the deadline.
    Late,
    /// A NaN or an infinity.
    NonFinite,
    /// Outside the limits.
    OutOfLimit,
}

/// Something the run's event list should say about this cycle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Notice {
    /// An answer came and was refused.
    Rejected(Rejection),
    /// The first fallback after applied answers, under this policy.
    FallbackApplied(Policy),
    /// The controller's command is applied again after misses.
    ControlResumed,
}

/// What one cycle collected before its decision: start it with
/// [`Arbiter::begin`], [`CycleAnswers::offer`] each arrival.
#[derive(Clone, Copy, Debug)]
pub struct CycleAnswers<C> {
    cycle: u64,
    live_generation: u32,
    max_age: u64,
    best: Option<(u64, C)>,
    stale: u32,
    ahead: u32,
    dead: u32,
}

impl<C: Copy> CycleAnswers<C> {
    /// Takes one arrival: the answer to `answered` from the process of
    /// `generation`. Returns how it stands; the wait for this cycle is over
    /// at [`Arrival::Current`].
    pub fn offer(&mut self, answered: u64, generation: u32, command: C) -> Arrival {
        let arrival = self.classify(answered, generation);
        match arrival {
            Arrival::Current | Arrival::Recent => {
                if self.best.is_none_or(|(j, _)| answered >= j) {
                    self.best = Some((answered, command));
                }
            }
            Arrival::Stale => self.stale = self.stale.saturating_add(1),
            Arrival::Ahead => self.ahead = self.ahead.saturating_add(1),
            Arrival::DeadGeneration => self.dead = self.dead.saturating_add(1),
        }
        arrival
    }

    /// How an answer to `answered` from `generation` would stand.
    #[must_use]
    pub fn classify(&self, answered: u64, generation: u32) -> Arrival {
        if generation != self.live_generation {
            Arrival::DeadGeneration
        } else if answered > self.cycle {
            Arrival::Ahead
        } else if answered == self.cycle {
            Arrival::Current
        } else if self.cycle - answered <= self.max_age {
            Arrival::Recent
        } else {
            Arrival::Stale
        }
    }

    /// The cycle being decided.
    #[must_use]
    pub fn cycle(&self) -> u64 {
        self.cycle
    }
}

/// The decision of one cycle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Decision<C> {
    /// Applied over the cycle.
    pub applied: C,
    /// The applied command is the policy's fallback.
    pub fallback: bool,
    /// Why the controller's answer was not applied, if it was not.
    pub rejected: Option<Rejection>,
    /// For the event list, in order (at most two).
    pub notices: [Option<Notice>; 2],
    /// `stop_after` consecutive misses reached: the run should stop after
    /// this cycle.
    pub stop: bool,
}

impl<C> Decision<C> {
    /// The notices, in order.
    pub fn notices(&self) -> impl Iterator<Item = Notice> + '_ {
        self.notices.iter().flatten().copied()
    }
}

/// The arbiter of one run.
#[derive(Clone, Debug)]
pub struct Arbiter<R: CommandRules> {
    rules: R,
    settings: ArbiterSettings,
    last_good: Option<R::Command>,
    consecutive_misses: u64,
    live_generation: u32,
}

impl<R: CommandRules> Arbiter<R> {
    /// An arbiter with nothing applied yet, listening to generation 1.
    #[must_use]
    pub fn new(rules: R, settings: ArbiterSettings) -> Self {
        Self {
            rules,
            settings,
            last_good: None,
            consecutive_misses: 0,
            live_generation: 1,
        }
    }

    /// A new controller process (generation `g`) is the live one: answers
    /// from any other are refused from now on.
    pub fn generation_started(&mut self, generation: u32) {
        self.live_generation = generation;
    }

    /// The live generation.
    #[must_use]
    pub fn live_generation(&self) -> u32 {
        self.live_generation
    }

    /// Misses in a row so far.
    #[must_use]
    pub fn consecutive_misses(&self) -> u64 {
        self.consecutive_misses
    }

    /// Starts collecting the answers of cycle `k`.
    #[must_use]
    pub fn begin(&self, k: u64) -> CycleAnswers<R::Command> {
        CycleAnswers {
            cycle: k,
            live_generation: self.live_generation,
            max_age: self.settings.max_age_cycles,
            best: None,
            stale: 0,
            ahead: 0,
            dead: 0,
        }
    }

    /// Decides cycle `answers.cycle()` once the wait is over. `safe` is the
    /// safe command for this cycle (asked for only when a fallback needs
    /// it). Sets the arbiter's flags and counts in `status`.
    pub fn decide(
        &mut self,
        answers: &CycleAnswers<R::Command>,
        safe: impl FnOnce() -> R::Command,
        status: &mut CycleStatus,
    ) -> Decision<R::Command> {
        status.stale = answers.stale.saturating_add(answers.dead);
        status.out_of_order = answers.ahead;
        let rejected = match answers.best {
            None => Some(Rejection::Late),
            Some((_, c)) if !self.rules.is_finite(&c) => Some(Rejection::NonFinite),
            Some((_, c)) if !self.rules.admits(&c) => Some(Rejection::OutOfLimit),
            Some(_) => None,
        };
        let mut notices = [None; 2];
        match (rejected, answers.best) {
            (None, Some((_, command))) => {
                if self.consecutive_misses > 0 {
                    notices[0] = Some(Notice::ControlResumed);
                }
                self.consecutive_misses = 0;
                self.last_good = Some(command);
                Decision {
                    applied: command,
                    fallback: false,
                    rejected: None,
                    notices,
                    stop: false,
                }
            }
            (why, _) => {
                let why = why.unwrap_or(Rejection::Late);
                match why {
                    Rejection::Late => status.controller_late = true,
                    Rejection::NonFinite => status.non_finite = true,
                    Rejection::OutOfLimit => status.out_of_limit = true,
                }
                status.fallback = true;
                let mut n = 0;
                if why != Rejection::Late {
                    notices[n] = Some(Notice::Rejected(why));
                    n += 1;
                }
                if self.consecutive_misses == 0 {
                    notices[n] = Some(Notice::FallbackApplied(self.settings.policy));
                }
                self.consecutive_misses += 1;
                let held = match self.settings.policy {
                    Policy::Safe => safe(),
                    Policy::Hold | Policy::Wait => self.last_good.unwrap_or_else(safe),
                };
                let stop_after = self.settings.stop_after;
                Decision {
                    applied: self.rules.as_fallback(&held),
                    fallback: true,
                    rejected: Some(why),
                    notices,
                    stop: stop_after > 0 && self.consecutive_misses >= stop_after,
                }
            }
        }
    }
}

/// The paper's command: a six-axis wrench (with the controller's unsaturated
/// wrench and sliding variable, for the record), checked against the
/// controller's force and torque limits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WrenchRules {
    /// The saturation limits.
    pub limits: controller::Limits,
}

impl CommandRules for WrenchRules {
    type Command = controller::Command;

    fn is_finite(&self, c: &controller::Command) -> bool {
        c.wrench.is_finite()
    }

    fn admits(&self, c: &controller::Command) -> bool {
        self.limits.admits(&c.wrench)
    }

    fn as_fallback(&self, held: &controller::Command) -> controller::Command {
        let w = self.limits.saturate(&held.wrench);
        controller::Command {
            wrench: w,
            unsaturated: w,
            surface: plant::DualVector::zero(),
        }
    }
}

/// A flight-board link's cumulative counts turned into this cycle's new
/// rejections: each bridge reports its totals, the log wants increments.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LinkTally {
    thrown: u64,
}

impl LinkTally {
    /// What the link threw away since its last report, given its new total
    /// of thrown-away frames and answers.
    pub fn new_rejections(&mut self, thrown_total: u64) -> u32 {
        let new = thrown_total.saturating_sub(self.thrown);
        self.thrown = thrown_total;
        u32::try_from(new).unwrap_or(u32::MAX)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use controller::{Command, Limits};
    use plant::nalgebra::Vector3;
    use plant::DualVector;

    fn command(fz: f64) -> Command {
        let w = DualVector::new(Vector3::new(0.0, 0.0, fz), Vector3::zeros());
        Command {
            wrench: w,
            unsaturated: w * 2.0,
            surface: DualVector::new(Vector3::new(1.0, 1.0, 1.0), Vector3::zeros()),
        }
    }

    fn limits() -> Limits {
        Limits {
            force_n: 50.0,
            torque_nm: 5.0,
        }
    }

    fn arbiter(policy: Policy, stop_after: u64) -> Arbiter<WrenchRules> {
        Arbiter::new(
            WrenchRules { limits: limits() },
            ArbiterSettings {
                policy,
                max_age_cycles: 0,
                stop_after,
            },
        )
    }

    const SAFE_FZ: f64 = 12.5;

    /// One cycle: `answer` (if any) answers cycle `k` from generation 1.
    fn cycle(
        a: &mut Arbiter<WrenchRules>,
        k: u64,
        answer: Option<Command>,
    ) -> (Decision<Command>, CycleStatus) {
        let mut answers = a.begin(k);
        if let Some(c) = answer {
            assert_eq!(answers.offer(k, a.live_generation(), c), Arrival::Current);
        }
        let mut status = CycleStatus::default();
        let d = a.decide(&answers, || command(SAFE_FZ), &mut status);
        (d, status)
    }

    fn fz(d: &Decision<Command>) -> f64 {
        d.applied.wrench.re.z
    }

    #[test]
    fn an_answer_in_time_finite_and_within_limits_is_applied_as_it_came() {
        let mut a = arbiter(Policy::Hold, 0);
        let (d, s) = cycle(&mut a, 0, Some(command(20.0)));
        assert_eq!(d.applied, command(20.0), "unsaturated and surface kept");
        assert!(!d.fallback && d.rejected.is_none() && !d.stop);
        assert_eq!(d.notices().count(), 0);
        assert_eq!(s, CycleStatus::default());
    }

    #[test]
    fn a_late_answer_under_hold_holds_the_last_good_command_saturated_and_stripped() {
        let mut a = arbiter(Policy::Hold, 0);
        cycle(&mut a, 0, Some(command(20.0)));
        let (d, s) = cycle(&mut a, 1, None);
        assert_eq!(fz(&d), 20.0);
        assert_eq!(d.applied.unsaturated, d.applied.wrench);
        assert_eq!(d.applied.surface, DualVector::zero());
        assert!(d.fallback && s.fallback && s.controller_late);
        assert_eq!(d.rejected, Some(Rejection::Late));
        assert_eq!(
            d.notices().collect::<Vec<_>>(),
            [Notice::FallbackApplied(Policy::Hold)]
        );
        // The second miss in a row says nothing new.
        let (d, _) = cycle(&mut a, 2, None);
        assert_eq!(d.notices().count(), 0);
        assert_eq!(a.consecutive_misses(), 2);
    }

    #[test]
    fn hold_and_wait_with_nothing_good_yet_fall_back_to_the_safe_command() {
        for policy in [Policy::Hold, Policy::Wait] {
            let mut a = arbiter(policy, 0);
            let (d, _) = cycle(&mut a, 0, None);
            assert_eq!(fz(&d), SAFE_FZ, "{policy:?}");
        }
    }

    #[test]
    fn safe_applies_the_safe_command_even_after_good_ones() {
        let mut a = arbiter(Policy::Safe, 0);
        cycle(&mut a, 0, Some(command(20.0)));
        let (d, _) = cycle(&mut a, 1, None);
        assert_eq!(fz(&d), SAFE_FZ);
        assert_eq!(
            d.notices().collect::<Vec<_>>(),
            [Notice::FallbackApplied(Policy::Safe)]
        );
    }

    #[test]
    fn the_fallback_is_saturated_to_the_limits() {
        let mut a = Arbiter::new(
            WrenchRules { limits: limits() },
            ArbiterSettings {
                policy: Policy::Safe,
                max_age_cycles: 0,
                stop_after: 0,
            },
        );
        let mut status = CycleStatus::default();
        let answers = a.begin(0);
        let d = a.decide(&answers, || command(1e6), &mut status);
        assert_eq!(fz(&d), 50.0);
    }

    #[test]
    fn a_non_finite_answer_is_rejected_and_reported_before_the_fallback() {
        let mut a = arbiter(Policy::Hold, 0);
        cycle(&mut a, 0, Some(command(20.0)));
        let (d, s) = cycle(&mut a, 1, Some(command(f64::NAN)));
        assert!(s.non_finite && s.fallback && !s.controller_late);
        assert_eq!(fz(&d), 20.0);
        assert_eq!(
            d.notices().collect::<Vec<_>>(),
            [
                Notice::Rejected(Rejection::NonFinite),
                Notice::FallbackApplied(Policy::Hold)
            ]
        );
        let (d, s) = cycle(&mut a, 2, Some(command(f64::INFINITY)));
        assert!(s.non_finite);
        assert_eq!(
            d.notices().collect::<Vec<_>>(),
            [Notice::Rejected(Rejection::NonFinite)]
        );
    }

    #[test]
    fn an_answer_out_of_limit_is_rejected() {
        let mut a = arbiter(Policy::Hold, 0);
        let (d, s) = cycle(&mut a, 0, Some(command(1e9)));
        assert!(s.out_of_limit && s.fallback);
        assert_eq!(d.rejected, Some(Rejection::OutOfLimit));
        assert_eq!(fz(&d), SAFE_FZ);
    }

    #[test]
    fn control_resumes_with_a_notice_and_the_miss_count_restarts() {
        let mut a = arbiter(Policy::Hold, 0);
        cycle(&mut a, 0, None);
        cycle(&mut a, 1, None);
        let (d, _) = cycle(&mut a, 2, Some(command(30.0)));
        assert_eq!(d.notices().collect::<Vec<_>>(), [Notice::ControlResumed]);
        assert_eq!(a.consecutive_misses(), 0);
        assert_eq!(fz(&d), 30.0);
    }

    #[test]
    fn stop_after_n_consecutive_misses_and_not_before() {
        let mut a = arbiter(Policy::Hold, 3);
        assert!(!cycle(&mut a, 0, None).0.stop);
        assert!(!cycle(&mut a, 1, None).0.stop);
        assert!(!cycle(&mut a, 2, Some(command(1.0))).0.stop, "reset");
        assert!(!cycle(&mut a, 3, None).0.stop);
        assert!(!cycle(&mut a, 4, Some(command(f64::NAN))).0.stop);
        assert!(cycle(&mut a, 5, None).0.stop, "the third miss in a row");
        let mut never = arbiter(Policy::Hold, 0);
        for k in 0..100 {
            assert!(!cycle(&mut never, k, None).0.stop);
        }
    }

    #[test]
    fn stale_ahead_and_dead_generation_answers_are_counted_and_never_applied() {
        let mut a = arbiter(Policy::Hold, 0);
        a.generation_started(2);
        let mut answers = a.begin(10);
        assert_eq!(answers.offer(9, 2, command(1.0)), Arrival::Stale);
        assert_eq!(answers.offer(3, 2, command(2.0)), Arrival::Stale);
        assert_eq!(answers.offer(11, 2, command(3.0)), Arrival::Ahead);
        assert_eq!(answers.offer(10, 1, command(4.0)), Arrival::DeadGeneration);
        let mut s = CycleStatus::default();
        let d = a.decide(&answers, || command(SAFE_FZ), &mut s);
        assert_eq!((s.stale, s.out_of_order), (3, 1));
        assert!(s.controller_late && d.fallback);
        assert_eq!(fz(&d), SAFE_FZ);
    }

    #[test]
    fn within_an_age_limit_the_newest_answer_wins() {
        let mut a = Arbiter::new(
            WrenchRules { limits: limits() },
            ArbiterSettings {
                policy: Policy::Hold,
                max_age_cycles: 3,
                stop_after: 0,
            },
        );
        let mut answers = a.begin(10);
        assert_eq!(answers.offer(8, 1, command(8.0)), Arrival::Recent);
        assert_eq!(answers.offer(6, 1, command(6.0)), Arrival::Stale);
        assert_eq!(answers.offer(9, 1, command(9.0)), Arrival::Recent);
        assert_eq!(answers.offer(7, 1, command(7.0)), Arrival::Recent);
        let mut s = CycleStatus::default();
        let d = a.decide(&answers, || command(SAFE_FZ), &mut s);
        assert_eq!(fz(&d), 9.0, "the newest, not the last to arrive");
        assert!(!d.fallback);
        assert_eq!(s.stale, 1);
    }

    #[test]
    fn a_link_tally_turns_totals_into_increments() {
        let mut t = LinkTally::default();
        assert_eq!(t.new_rejections(0), 0);
        assert_eq!(t.new_rejections(5), 5);
        assert_eq!(t.new_rejections(5), 0);
        assert_eq!(t.new_rejections(7), 2);
        // A total that went down (a bridge that started over) is no
        // rejection, and counting goes on from it.
        assert_eq!(t.new_rejections(1), 0);
        assert_eq!(t.new_rejections(8), 7);
    }
}
