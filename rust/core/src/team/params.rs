//! The input of a team batch: one row per robot (the long format), its validation, and the
//! teams built from it.
//!
//! Every row names its team (`team`, an integer id) and its place in the team's chain (`robot`,
//! 0..n). Per-robot columns (initial state, m, inertia, d) vary along a team; the team-level
//! columns (gains, potentials, switching angles, supervisor constants) must repeat the same value
//! on every row of a team. Errors name the column, the input row, the value, and the team and
//! robot: `m[7] = 0: must be > 0 (team 3, robot 1)`.

use std::collections::BTreeMap;

use nalgebra::DVector;

use crate::columns::{Level, TEAM_COLUMNS, team_column};
use crate::control::Gains;
use crate::error::Error;
use crate::model::{Plant, State};
use crate::params::Settings;
use crate::supervisor::{Supervisor, SupervisorKind};
use crate::team::bounds::{cm_bound_team, kappa_max_team};
use crate::team::potentials::{Graph, Potentials};

/// One robot of a team: where it came from, its initial state and its plant (2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Member {
    /// The input row (0-based).
    pub row: usize,
    pub initial: State,
    pub plant: Plant,
}

/// One team, validated, its robots in chain order, its derived constants resolved.
#[derive(Debug, Clone, PartialEq)]
pub struct Team {
    pub id: i64,
    pub members: Vec<Member>,
    pub sigma0: u8,
    pub gains: Gains,
    pub potentials: Potentials,
    /// theta_1 and theta_2, indexed by sigma - 1.
    pub theta: [f64; 2],
    pub delta_o: f64,
    pub delta_m: f64,
    pub tau_d: f64,
    /// c_m as used: the input, or the team bound; NaN when neither is positive (dwell only).
    pub c_m: f64,
}

impl Team {
    pub fn n(&self) -> usize {
        self.members.len()
    }

    pub fn theta_sigma(&self, sigma: u8) -> f64 {
        self.theta[usize::from(sigma - 1)]
    }

    /// The smallest mass of the team, which bounds kappa_bar_v from below by ||v_e||^2.
    pub fn m_min(&self) -> f64 {
        self.members
            .iter()
            .map(|r| r.plant.m)
            .fold(f64::INFINITY, f64::min)
    }

    /// The team's state, coordinate-major: (x_1..x_n, y_1..y_n, theta_1.., v_1.., w_1..).
    pub fn initial_state(&self) -> DVector<f64> {
        let n = self.n();
        DVector::from_fn(5 * n, |i, _| self.members[i % n].initial[i / n])
    }
}

/// Validate the columns (each of one length, in the order of [`TEAM_COLUMNS`]) and build the
/// teams, sorted by team id. The first offending value is reported.
pub fn teams_from_columns(
    columns: &[&[f64]],
    settings: &Settings,
    graph: Graph,
) -> Result<Vec<Team>, Error> {
    settings.validate()?;
    if columns.len() != TEAM_COLUMNS.len() {
        return Err(Error::InvalidSetting {
            name: "columns",
            value: columns.len().to_string(),
            reason: format!(
                "expected the {} columns {:?}",
                TEAM_COLUMNS.len(),
                TEAM_COLUMNS
                    .iter()
                    .map(|c| c.column.name)
                    .collect::<Vec<_>>()
            ),
        });
    }
    let rows = columns[0].len();
    if rows == 0 {
        return Err(Error::InvalidSetting {
            name: "columns",
            value: "0 rows".into(),
            reason: "no robots".into(),
        });
    }
    for (entry, values) in TEAM_COLUMNS.iter().zip(columns) {
        let name = entry.column.name;
        if values.len() != rows {
            return Err(Error::InvalidSetting {
                name: "columns",
                value: format!("{name} has {} values", values.len()),
                reason: format!("every column must have the {rows} values of team"),
            });
        }
    }
    let ids = (
        columns[const { team_column("team") }],
        columns[const { team_column("robot") }],
    );
    // Checked before the others, so that later messages can name the team and robot.
    let who = |row: usize| format!(" (team {}, robot {})", ids.0[row] as i64, ids.1[row] as i64);
    for (entry, values) in TEAM_COLUMNS.iter().zip(columns) {
        let (field, rule) = (entry.column.name, entry.column.rule);
        for (row, &value) in values.iter().enumerate() {
            if let Some(reason) = rule.broken(value, settings.dt) {
                let whose = if entry.level == Level::Id {
                    String::new()
                } else {
                    who(row)
                };
                return Err(Error::InvalidValue {
                    field,
                    robot: row,
                    value,
                    reason: format!("{reason}{whose}"),
                });
            }
        }
    }

    let mut groups: BTreeMap<i64, Vec<usize>> = BTreeMap::new();
    for (row, &id) in ids.0.iter().enumerate() {
        groups.entry(id as i64).or_default().push(row);
    }
    groups
        .into_iter()
        .map(|(id, rows)| build_team(id, &rows, columns, settings.supervisor, graph))
        .collect()
}

/// One team from its rows (in input order), checked for size, indices and team-level columns.
fn build_team(
    id: i64,
    rows: &[usize],
    columns: &[&[f64]],
    kind: SupervisorKind,
    graph: Graph,
) -> Result<Team, Error> {
    // `col!("m")` is the column m, its index a constant (no name is looked up per row)
    macro_rules! col {
        ($name:literal) => {
            columns[const { team_column($name) }]
        };
    }
    let n = rows.len();
    let first = rows[0];
    if n < 2 {
        return Err(Error::InvalidValue {
            field: "team",
            robot: first,
            value: id as f64,
            reason: format!("team {id} has 1 robot; a team needs n >= 2 robots"),
        });
    }
    let mut slots: Vec<Option<usize>> = vec![None; n];
    for &row in rows {
        let r = col!("robot")[row];
        let fail = |reason: String| Error::InvalidValue {
            field: "robot",
            robot: row,
            value: r,
            reason,
        };
        let slot = slots.get_mut(r as usize).ok_or_else(|| {
            fail(format!(
                "team {id} has {n} robots, so its robot indices must be 0..{}",
                n - 1
            ))
        })?;
        if let Some(other) = *slot {
            return Err(fail(format!(
                "team {id} has robot {r} twice (rows {other} and {row})"
            )));
        }
        *slot = Some(row);
    }
    for (entry, values) in TEAM_COLUMNS.iter().zip(columns) {
        if entry.level != Level::Team {
            continue;
        }
        let name = entry.column.name;
        let reference = values[first];
        for &row in rows {
            let value = values[row];
            let same = value == reference || (value.is_nan() && reference.is_nan());
            if !same {
                return Err(Error::InvalidValue {
                    field: name,
                    robot: row,
                    value,
                    reason: format!(
                        "team {id} has {name} = {reference} at row {first}; a team-level column \
                         must be the same on every row of the team"
                    ),
                });
            }
        }
    }

    macro_rules! get {
        ($name:literal) => {
            col!($name)[first]
        };
    }
    let members = slots
        .iter()
        .flatten()
        .map(|&row| Member {
            row,
            initial: State::from(
                [
                    col!("x0"),
                    col!("y0"),
                    col!("theta0"),
                    col!("v0"),
                    col!("w0"),
                ]
                .map(|c| c[row]),
            ),
            plant: Plant {
                m: col!("m")[row],
                inertia: col!("inertia")[row],
                d: col!("d")[row],
            },
        })
        .collect();
    let potentials = Potentials {
        graph,
        k_v: get!("k_v"),
        k_theta: get!("k_theta"),
    };
    let theta = [get!("theta1"), get!("theta2")];
    let (delta_o, delta_m) = (get!("delta_o"), get!("delta_m"));
    let given = get!("c_m");
    let c_m = if given.is_nan() {
        let bound = cm_bound_team(&potentials, n, theta, delta_o, delta_m);
        match (bound > 0.0, kind) {
            (true, _) => bound,
            (false, SupervisorKind::Dwell) => f64::NAN,
            (false, SupervisorKind::Theorem | SupervisorKind::Strict) => {
                return Err(Error::InvalidValue {
                    field: "c_m",
                    robot: first,
                    value: given,
                    reason: format!(
                        "the team bound on c_m is not positive here (cm_bound = {bound} for \
                         theta1 = {}, theta2 = {}, delta_m/delta_o = {}, the {} graph of n = \
                         {n}); pass c_m for team {id}",
                        theta[0],
                        theta[1],
                        delta_m / delta_o,
                        graph.as_str(),
                    ),
                });
            }
        }
    } else {
        given
    };
    Ok(Team {
        id,
        members,
        sigma0: get!("sigma0") as u8,
        gains: Gains {
            b: get!("b"),
            b_w: get!("b_w"),
            k_w: get!("k_w"),
        },
        potentials,
        theta,
        delta_o,
        delta_m,
        tau_d: get!("tau_d"),
        c_m,
    })
}

/// The centralized supervisor: the single robot's rule with the team's constants (bounds.rs).
impl Team {
    /// kappa_max of condition 1); NaN (never slow enough) when c_m is NaN.
    pub fn kappa_max(&self) -> f64 {
        kappa_max_team(self.gains.b, self.c_m, self.delta_o, self.m_min(), self.n())
    }

    /// The single robot's decision rule with the team's thresholds.
    pub fn supervisor(&self, kind: SupervisorKind, dt: f64) -> Supervisor {
        Supervisor {
            kind,
            kappa_max: self.kappa_max(),
            level: self.delta_o * self.delta_o,
            delta_m: self.delta_m,
            n_d: (self.tau_d / dt).round() as u64,
        }
    }
}
