//! Many teams at once: rayon over teams, each run independent, so the results are the same bit
//! for bit whatever the number of threads.

use std::sync::atomic::AtomicBool;

use rayon::prelude::*;

use crate::batch::in_pool;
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
    in_pool(threads, teams.len(), cancel, work)
}
