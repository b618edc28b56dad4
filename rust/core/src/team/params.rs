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

use crate::control::Gains;
use crate::error::Error;
use crate::model::{Plant, State};
use crate::params::Settings;
use crate::supervisor::{Supervisor, SupervisorKind};
use crate::team::bounds::{cm_bound_team, kappa_max_team};
use crate::team::potentials::{Graph, Potentials};

/// The input columns, in the order the binding passes them.
pub const TEAM_COLUMNS: [&str; 22] = [
    "team", "robot", "x0", "y0", "theta0", "v0", "w0", "m", "inertia", "d", "sigma0", "b", "b_w",
    "k_w", "k_v", "k_theta", "theta1", "theta2", "delta_o", "delta_m", "tau_d", "c_m",
];

/// The columns that must hold one value per team.
pub const TEAM_LEVEL: [&str; 12] = [
    "sigma0", "b", "b_w", "k_w", "k_v", "k_theta", "theta1", "theta2", "delta_o", "delta_m",
    "tau_d", "c_m",
];

const POSITIVE: [&str; 9] = [
    "m", "inertia", "b", "b_w", "k_w", "k_v", "k_theta", "delta_o", "delta_m",
];
const NON_NEGATIVE: [&str; 2] = ["d", "tau_d"];

/// Team ids and robot indices are carried as f64 and must be integers that f64 holds exactly.
const MAX_ID: f64 = 9_007_199_254_740_992.0; // 2^53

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

fn whole(value: f64) -> bool {
    value.is_finite() && value.fract() == 0.0 && value.abs() <= MAX_ID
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
    let index = |name: &str| TEAM_COLUMNS.iter().position(|c| *c == name).unwrap_or(0);
    let col = |name: &str| columns[index(name)];
    for (name, values) in TEAM_COLUMNS.iter().zip(columns) {
        if values.len() != rows {
            return Err(Error::InvalidSetting {
                name: "columns",
                value: format!("{name} has {} values", values.len()),
                reason: format!("every column must have the {rows} values of team"),
            });
        }
    }
    // Checked before the others, so that later messages can name the team and robot.
    let who = |row: usize| {
        format!(
            " (team {}, robot {})",
            col("team")[row] as i64,
            col("robot")[row] as i64
        )
    };
    for (name, values) in TEAM_COLUMNS.iter().zip(columns) {
        for (row, &value) in values.iter().enumerate() {
            let fail = |reason: &str| {
                let whose = if matches!(*name, "team" | "robot") {
                    String::new()
                } else {
                    who(row)
                };
                Err(Error::InvalidValue {
                    field: name,
                    robot: row,
                    value,
                    reason: format!("{reason}{whose}"),
                })
            };
            let finite = value.is_finite() || (*name == "c_m" && value.is_nan());
            if !finite {
                return fail("must be finite");
            }
            if *name == "team" && !whole(value) {
                return fail("a team id must be an integer");
            }
            if *name == "robot" && !(whole(value) && value >= 0.0) {
                return fail("a robot index must be an integer >= 0");
            }
            if POSITIVE.contains(name) && value <= 0.0 {
                return fail("must be > 0");
            }
            if NON_NEGATIVE.contains(name) && value < 0.0 {
                return fail("must be >= 0");
            }
            if *name == "sigma0" && value != 1.0 && value != 2.0 {
                return fail("the switching signal must be 1 or 2");
            }
            if *name == "c_m" && value <= 0.0 {
                return fail("c_m of (13) must be > 0 (or NaN for the team bound)");
            }
        }
    }

    let mut groups: BTreeMap<i64, Vec<usize>> = BTreeMap::new();
    for (row, &id) in col("team").iter().enumerate() {
        groups.entry(id as i64).or_default().push(row);
    }
    groups
        .into_iter()
        .map(|(id, rows)| build_team(id, &rows, &col, settings.supervisor, graph))
        .collect()
}

/// One team from its rows (in input order), checked for size, indices and team-level columns.
fn build_team<'a>(
    id: i64,
    rows: &[usize],
    col: &impl Fn(&str) -> &'a [f64],
    kind: SupervisorKind,
    graph: Graph,
) -> Result<Team, Error> {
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
        let r = col("robot")[row];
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
    for name in TEAM_LEVEL {
        let values = col(name);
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

    let get = |name: &str| col(name)[first];
    let members = slots
        .iter()
        .flatten()
        .map(|&row| {
            let at = |name: &str| col(name)[row];
            Member {
                row,
                initial: State::from([at("x0"), at("y0"), at("theta0"), at("v0"), at("w0")]),
                plant: Plant {
                    m: at("m"),
                    inertia: at("inertia"),
                    d: at("d"),
                },
            }
        })
        .collect();
    let potentials = Potentials {
        graph,
        k_v: get("k_v"),
        k_theta: get("k_theta"),
    };
    let theta = [get("theta1"), get("theta2")];
    let (delta_o, delta_m) = (get("delta_o"), get("delta_m"));
    let given = get("c_m");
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
        sigma0: get("sigma0") as u8,
        gains: Gains {
            b: get("b"),
            b_w: get("b_w"),
            k_w: get("k_w"),
        },
        potentials,
        theta,
        delta_o,
        delta_m,
        tau_d: get("tau_d"),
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
