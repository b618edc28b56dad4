//! Shared helpers of the team tests: teams built through the public long-format column API.

#![allow(dead_code)]

use passwmr_core::team::{Graph, TEAM_COLUMNS, Team, teams_from_columns};
use passwmr_core::{Error, Settings, SupervisorKind};

/// The single-robot tests' settings, on the grid: teams switch on the grid.
pub fn settings(supervisor: SupervisorKind, dt: f64, t_end: f64) -> Settings {
    Settings {
        switching: passwmr_core::Switching::Grid,
        ..crate::common::settings(supervisor, dt, t_end)
    }
}

/// One row of the long table: overrides of the defaults.
pub type Row = Vec<(&'static str, f64)>;

/// The columns of TEAM_COLUMNS for these rows, by name: the core's default where a row does not
/// set a column (the required ones, team, robot and the start, at 0); the last setting wins.
pub fn columns(rows: &[Row]) -> Vec<Vec<f64>> {
    for (name, _) in rows.iter().flatten() {
        assert!(
            TEAM_COLUMNS.iter().any(|c| c.column.name == *name),
            "no team column {name:?}"
        );
    }
    TEAM_COLUMNS
        .iter()
        .map(|c| {
            let default = c.column.default.unwrap_or(0.0);
            rows.iter()
                .map(|row| {
                    row.iter()
                        .rev()
                        .find(|(n, _)| *n == c.column.name)
                        .map_or(default, |(_, v)| *v)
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
pub use crate::common::Stream;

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
