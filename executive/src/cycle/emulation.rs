//! An emulated link on the shared-memory path (`--link-delay`,
//! `--link-jitter`, `--link-loss`): a seeded delay line between the control
//! law and the executive, so an `--afap` run with emulation is as
//! repeatable as one without.
//!
//! Owns which past command an answer carries, or that it is lost. Room for
//! the longest delay is made when the line is built; passing a command
//! through it never allocates.

use std::collections::VecDeque;

use controller::Command;
use plant::measurement::Rng;

/// A link emulated on the shared-memory path: the wrench applied at cycle k
/// is the one the controller computed for cycle `k - d - j`, where `d` is
/// the delay and `j` a jitter drawn uniformly from `0..=jitter` each cycle
/// (both in cycles), and each answer is lost with probability `loss`. A
/// lost answer, or one with no command old enough yet, is sent as
/// `NO_WRENCH`: the executive applies its fallback at once.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinkEmulation {
    /// Delay [cycles].
    pub delay: u64,
    /// Largest extra delay [cycles].
    pub jitter: u64,
    /// Probability of losing an answer.
    pub loss: f64,
    /// Seed of the jitter and loss draws.
    pub seed: u64,
}

/// The delay line of one controller process.
#[derive(Clone, Debug)]
pub struct DelayLine {
    emulation: LinkEmulation,
    /// Past commands, newest last.
    history: VecDeque<(u64, Command)>,
    capacity: usize,
    draws: Rng,
}

impl DelayLine {
    /// An empty line for `emulation`, with its room made now.
    #[must_use]
    pub fn new(emulation: LinkEmulation) -> Self {
        let capacity = usize::try_from(emulation.delay.saturating_add(emulation.jitter))
            .unwrap_or(usize::MAX)
            .saturating_add(1);
        Self {
            emulation,
            history: VecDeque::with_capacity(capacity),
            capacity,
            draws: Rng::seeded(emulation.seed),
        }
    }

    /// Takes the command computed for cycle `k` and gives the one the link
    /// delivers now, or `None` when this answer is lost or nothing is old
    /// enough yet.
    pub fn pass(&mut self, k: u64, computed: Command) -> Option<Command> {
        let e = self.emulation;
        if self.history.len() == self.capacity {
            self.history.pop_front();
        }
        self.history.push_back((k, computed));
        let jitter = if e.jitter > 0 {
            self.draws.next_u64() % (e.jitter + 1)
        } else {
            0
        };
        let lost = e.loss > 0.0 && self.draws.uniform_open0() < e.loss;
        let wanted = k.checked_sub(e.delay + jitter)?;
        let (_, old) = self.history.iter().find(|(j, _)| *j == wanted)?;
        (!lost).then_some(*old)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use plant::DualVector;

    fn command(k: u64) -> Command {
        let w = DualVector::from_array([k as f64, 0.0, 0.0, 0.0, 0.0, 0.0]);
        Command {
            wrench: w,
            unsaturated: w,
            surface: DualVector::zero(),
        }
    }

    fn line(delay: u64, jitter: u64, loss: f64) -> DelayLine {
        DelayLine::new(LinkEmulation {
            delay,
            jitter,
            loss,
            seed: 7,
        })
    }

    #[test]
    fn a_fixed_delay_delivers_the_command_of_that_many_cycles_before() {
        let mut l = line(3, 0, 0.0);
        for k in 0..20 {
            let got = l.pass(k, command(k));
            if k < 3 {
                assert_eq!(got, None, "nothing old enough at {k}");
            } else {
                assert_eq!(got, Some(command(k - 3)));
            }
        }
    }

    #[test]
    fn jitter_stays_within_its_bound_and_the_same_seed_repeats() {
        let (mut a, mut b) = (line(2, 4, 0.0), line(2, 4, 0.0));
        for k in 0..200 {
            let (x, y) = (a.pass(k, command(k)), b.pass(k, command(k)));
            assert_eq!(x, y);
            if let Some(c) = x {
                let age = k - c.wrench.re.x as u64;
                assert!((2..=6).contains(&age), "age {age} at {k}");
            }
        }
    }

    #[test]
    fn loss_loses_about_its_share() {
        let mut l = line(0, 0, 0.25);
        let lost = (0..4000)
            .filter(|&k| l.pass(k, command(k)).is_none())
            .count();
        assert!((800..1200).contains(&lost), "{lost} of 4000");
    }
}
