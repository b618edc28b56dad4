//! Many teams at once: rayon over teams, each run independent, so the results are the same bit
//! for bit whatever the number of threads.

use std::sync::atomic::{AtomicBool, Ordering};

use rayon::prelude::*;

use crate::error::Error;
use crate::params::Settings;
use crate::team::params::Team;
use crate::team::run::{TeamRun, run_team};

/// Run every team; `threads = None` uses rayon's global pool. Results are in the order of `teams`.
pub fn run_teams(
    teams: &[Team],
    settings: &Settings,
    threads: Option<usize>,
    cancel: &AtomicBool,
) -> Result<Vec<TeamRun>, Error> {
    let work = || -> Option<Vec<TeamRun>> {
        teams
            .par_iter()
            .map(|team| run_team(team, settings, cancel))
            .collect()
    };
    let runs = match threads {
        None => work(),
        Some(0) => {
            return Err(Error::InvalidSetting {
                name: "threads",
                value: "0".into(),
                reason: "must be >= 1 (or None for all cores)".into(),
            });
        }
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .map_err(|e| Error::InvalidSetting {
                name: "threads",
                value: n.to_string(),
                reason: e.to_string(),
            })?
            .install(work),
    };
    match runs {
        Some(runs) if !cancel.load(Ordering::Relaxed) => Ok(runs),
        _ => Err(Error::Interrupted),
    }
}
