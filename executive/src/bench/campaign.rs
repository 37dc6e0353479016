//! What a campaign costs: the paper's 20-s scenario flown in this process
//! as `campaign run` flies it, one run at a time on one thread (the `sim`
//! time, warm: no process start), then on every core at once (runs a
//! second per core, the figure of merit of a campaign).

use std::time::Instant;

use serde::Serialize;

use super::measure::MeasureError;
use crate::config::Config;

/// The campaign's figures.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CampaignFigures {
    /// Runs on one thread, and again on each core.
    pub runs: usize,
    /// One thread: the median wall time of a run [ms].
    pub ms_per_run: f64,
    /// One thread: the fastest run [ms].
    pub ms_per_run_min: f64,
    /// Threads of the parallel part (the host's cores).
    pub threads: usize,
    /// All threads at once: runs a second per thread.
    pub runs_per_s_per_core: f64,
}

/// Flies `runs` runs on one thread, then `runs` a thread on every core.
pub fn measure(runs: usize) -> Result<CampaignFigures, MeasureError> {
    let scenario = Config::default()
        .scenario("<defaults>")
        .map_err(|e| MeasureError::Output {
            what: "campaign".to_string(),
            detail: e.to_string(),
        })?;
    let runs = runs.max(1);
    let fly = || {
        let start = Instant::now();
        std::hint::black_box(crate::sim::run(&scenario, |_| {}));
        start.elapsed().as_secs_f64()
    };
    fly(); // warm the caches and the allocator
    let mut one: Vec<f64> = (0..runs).map(|_| fly()).collect();
    one.sort_by(f64::total_cmp);
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let start = Instant::now();
    crate::batch::in_parallel(runs * threads, threads, |_| fly(), |_, _| {});
    let wall = start.elapsed().as_secs_f64();
    Ok(CampaignFigures {
        runs,
        ms_per_run: one[one.len() / 2] * 1e3,
        ms_per_run_min: one[0] * 1e3,
        threads,
        runs_per_s_per_core: (runs * threads) as f64 / wall / threads as f64,
    })
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_figures_are_made_of_the_runs_flown() {
        let f = super::measure(2).expect("measures");
        assert_eq!(f.runs, 2);
        assert!(f.ms_per_run_min <= f.ms_per_run && f.ms_per_run > 0.0);
        assert!(f.runs_per_s_per_core > 0.0 && f.threads >= 1);
    }
}
