//! Many robots at once: rayon over robots, each run independent, so the results are the same
//! bit for bit whatever the number of threads.

use std::sync::atomic::{AtomicBool, Ordering};

use rayon::prelude::*;

use crate::error::Error;
use crate::params::{Robot, Settings};
use crate::run::{RobotRun, run_robot};

/// Run every robot; `threads = None` uses rayon's global pool. Results are in input order.
pub fn run_batch(
    robots: &[Robot],
    settings: &Settings,
    threads: Option<usize>,
    cancel: &AtomicBool,
) -> Result<Vec<RobotRun>, Error> {
    let work = || -> Option<Vec<RobotRun>> {
        robots
            .par_iter()
            .map(|robot| run_robot(robot, settings, cancel))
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
