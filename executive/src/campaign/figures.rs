//! The figures a campaign collects from each run: the deterministic
//! numbers of `sim --json`, by the path `sim --json` shows them at
//! (`position.overshoot_m`, `force_variance[2]`). Wall time, the real-time
//! factor and memory are left out: they are the host's, not the run's, and
//! would make two campaigns of the same file differ.

use serde_json::Value;

use super::CampaignError;

/// One figure: its path in `sim --json`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Figure(pub &'static str);

impl Figure {
    /// Every figure, in the order results list them.
    pub const ALL: [Self; 22] = [
        Self("cycles"),
        Self("diverged_at_cycle"),
        Self("rotors.infeasible_cycles"),
        Self("rotors.max_rotor_speed_radps"),
        Self("position.overshoot_m"),
        Self("position.settling_time_s"),
        Self("position.settling_time_5pct_s"),
        Self("position.steady_state_error_m"),
        Self("position.force_variance_sum"),
        Self("position.force_variance_mean"),
        Self("attitude.overshoot"),
        Self("attitude.settling_time_s"),
        Self("attitude.settling_time_5pct_s"),
        Self("attitude.steady_state_error"),
        Self("attitude.torque_variance_sum"),
        Self("attitude.torque_variance_mean"),
        Self("force_variance[0]"),
        Self("force_variance[1]"),
        Self("force_variance[2]"),
        Self("torque_variance[0]"),
        Self("torque_variance[1]"),
        Self("torque_variance[2]"),
    ];

    /// The figure called `name`.
    pub fn named(name: &str) -> Result<Self, CampaignError> {
        Self::ALL
            .iter()
            .copied()
            .find(|f| f.0 == name)
            .ok_or_else(|| CampaignError::Figure {
                name: name.to_string(),
                known: Self::ALL.iter().map(|f| f.0).collect::<Vec<_>>().join(", "),
            })
    }

    /// Its value in a `sim --json` object, as written there: a number, or
    /// null where the run has none (never settled, did not diverge).
    #[must_use]
    pub fn of(self, report: &Value) -> Value {
        self.find(report)
            .filter(|v| v.is_number())
            .cloned()
            .unwrap_or(Value::Null)
    }

    fn find(self, report: &Value) -> Option<&Value> {
        let mut at = report;
        for part in self.0.split('.') {
            at = match part.split_once('[') {
                Some((name, i)) => {
                    let i: usize = i.trim_end_matches(']').parse().ok()?;
                    at.get(name)?.get(i)?
                }
                None => at.get(part)?,
            };
        }
        Some(at)
    }
}
