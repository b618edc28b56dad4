//! Shared helpers of the team tests: teams built through the public long-format column API.

#![allow(dead_code)]

use passwmr_core::team::{Graph, TEAM_COLUMNS, Team, teams_from_columns};
use passwmr_core::{Error, Settings, SupervisorKind};

/// The default of every team column (as in passwmr.team.TEAM_DEFAULTS); team = robot = 0.
pub fn default(name: &str) -> f64 {
    match name {
        "sigma0" | "m" | "inertia" | "b" | "b_w" | "k_w" | "k_v" | "k_theta" => 1.0,
        "theta2" => std::f64::consts::FRAC_PI_2,
        "delta_o" => 0.1,
        "delta_m" => 0.01,
        "c_m" => f64::NAN,
        _ => 0.0,
    }
}

pub fn settings(supervisor: SupervisorKind, dt: f64, t_end: f64) -> Settings {
    Settings {
        dt,
        t_end,
        supervisor,
        controller: passwmr_core::Controller::Switching,
        decouple: true,
        log_switches: 1000,
        record_every: None,
        world: None,
        switching: passwmr_core::Switching::Grid, // teams switch on the grid
    }
}

/// One row of the long table: overrides of the defaults.
pub type Row = Vec<(&'static str, f64)>;

/// The columns of TEAM_COLUMNS for these rows.
pub fn columns(rows: &[Row]) -> Vec<Vec<f64>> {
    TEAM_COLUMNS
        .iter()
        .map(|name| {
            rows.iter()
                .map(|row| {
                    row.iter()
                        .rev()
                        .find(|(n, _)| n == name)
                        .map_or(default(name), |(_, v)| *v)
                })
                .collect()
        })
        .collect()
}

pub fn teams(rows: &[Row], settings: &Settings, graph: Graph) -> Result<Vec<Team>, Error> {
    let columns = columns(rows);
    let slices: Vec<&[f64]> = columns.iter().map(Vec::as_slice).collect();
    teams_from_columns(&slices, settings, graph)
}

// The same stream as the single-robot tests'.
#[path = "../common/mod.rs"]
mod common;
pub use common::Stream;

/// The rows of team `id` with n robots at random about the origin with random plants; `shared`
/// overrides team-level columns on every row.
pub fn random_team(
    stream: &mut Stream,
    id: f64,
    n: usize,
    shared: &[(&'static str, f64)],
) -> Vec<Row> {
    (0..n)
        .map(|k| {
            let mut row: Row = vec![
                ("team", id),
                ("robot", k as f64),
                ("x0", stream.uniform(-2.0, 2.0)),
                ("y0", stream.uniform(-2.0, 2.0)),
                ("theta0", stream.uniform(-3.0, 3.0)),
                ("v0", stream.uniform(-0.3, 0.3)),
                ("w0", stream.uniform(-0.5, 0.5)),
                ("m", stream.uniform(0.5, 2.0)),
                ("inertia", stream.uniform(0.5, 2.0)),
                ("d", stream.uniform(0.0, 0.3)),
            ];
            row.extend_from_slice(shared);
            row
        })
        .collect()
}
