//! passwmr._core functions for teams of robots (Sec. V): the long-format columns in, per-team and
//! per-robot columns out. As for single robots, inputs are checked attached, the batch runs
//! detached (interrupt.rs).

use numpy::IntoPyArray;
use passwmr_core::Error;
use passwmr_core::Settings;
use passwmr_core::team::{Graph, TEAM_COLUMNS, Team, TeamRun, run_teams, teams_from_columns};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors::to_pyerr;
use crate::interrupt::detach_interruptible;
use crate::{extract_columns, one_of, parse_settings, record};

/// A team column as Python's passwmr.team.TeamColumn takes it: a column's record and its level.
type TeamRecord = (
    &'static str,
    Option<f64>,
    &'static str,
    &'static str,
    &'static str,
    &'static str,
);

const STATE: [&str; 5] = ["x", "y", "theta", "v", "w"];
/// The supervisors a team runs (the core's team run has no condition 4)).
const TEAM_SUPERVISORS: [&str; 2] = ["theorem", "dwell"];

/// Gather one field of every item into a numpy array (a move into numpy, no copy).
macro_rules! column {
    ($dict:ident, $py:ident, $name:expr, $iter:expr) => {
        $dict.set_item($name, $iter.collect::<Vec<_>>().into_pyarray($py))?
    };
}

fn parse_graph(graph: &str) -> Result<Graph, Error> {
    Graph::parse(graph).ok_or_else(|| Error::InvalidSetting {
        name: "graph",
        value: format!("{graph:?}"),
        reason: "expected \"chain\" or \"complete\"".into(),
    })
}

#[allow(clippy::too_many_arguments)]
fn prepare(
    py: Python<'_>,
    columns: &Bound<'_, PyDict>,
    graph: &str,
    dt: f64,
    t_end: f64,
    supervisor: &str,
    decouple: bool,
    log_switches: i64,
    record_every: Option<i64>,
    threads: Option<i64>,
) -> PyResult<(Vec<Team>, Settings, Option<usize>)> {
    let arrays = extract_columns(columns, TEAM_COLUMNS.iter().map(|c| c.column.name))?;
    let slices = arrays
        .iter()
        .map(|a| a.as_slice().map_err(PyErr::from))
        .collect::<PyResult<Vec<&[f64]>>>()?;
    // "strict"'s condition 4) needs phi_v at the last switch, which the team run does not keep;
    // "rotating" has no switch, and a team switches its shared sigma
    if !TEAM_SUPERVISORS.contains(&supervisor) {
        let refused = Error::InvalidSetting {
            name: "supervisor",
            value: format!("{supervisor:?}"),
            reason: format!("expected {}", one_of(&TEAM_SUPERVISORS)),
        };
        return Err(to_pyerr(py, refused));
    }
    let checked = parse_settings(
        dt,
        t_end,
        supervisor,
        decouple,
        log_switches,
        record_every,
        threads,
    )
    .and_then(|(settings, threads)| {
        let graph = parse_graph(graph)?;
        teams_from_columns(&slices, &settings, graph).map(|teams| (teams, settings, threads))
    });
    checked.map_err(|e| to_pyerr(py, e))
}

/// Check the long-format columns and the settings as simulate_team would.
#[pyfunction]
#[pyo3(signature = (columns, graph, dt, t_end, supervisor, log_switches, record_every, threads))]
#[allow(clippy::too_many_arguments)]
fn validate_team(
    py: Python<'_>,
    columns: &Bound<'_, PyDict>,
    graph: &str,
    dt: f64,
    t_end: f64,
    supervisor: &str,
    log_switches: i64,
    record_every: Option<i64>,
    threads: Option<i64>,
) -> PyResult<()> {
    prepare(
        py,
        columns,
        graph,
        dt,
        t_end,
        supervisor,
        true,
        log_switches,
        record_every,
        threads,
    )
    .map(|_| ())
}

/// (summary, robots, switches, trajectory, team_trajectory) column dictionaries; the last two
/// are None unless record_every is set.
type TeamTables<'py> = (
    Bound<'py, PyDict>,
    Bound<'py, PyDict>,
    Bound<'py, PyDict>,
    Option<Bound<'py, PyDict>>,
    Option<Bound<'py, PyDict>>,
);

/// Run the teams; returns the tables of TeamTables as dicts of numpy arrays.
#[pyfunction]
#[pyo3(signature = (columns, graph, dt, t_end, supervisor, decouple, log_switches, record_every, threads))]
#[allow(clippy::too_many_arguments)]
fn simulate_team<'py>(
    py: Python<'py>,
    columns: &Bound<'py, PyDict>,
    graph: &str,
    dt: f64,
    t_end: f64,
    supervisor: &str,
    decouple: bool,
    log_switches: i64,
    record_every: Option<i64>,
    threads: Option<i64>,
) -> PyResult<TeamTables<'py>> {
    let (teams, settings, threads) = prepare(
        py,
        columns,
        graph,
        dt,
        t_end,
        supervisor,
        decouple,
        log_switches,
        record_every,
        threads,
    )?;
    let robot_steps = teams
        .iter()
        .map(|t| t.members.len() as u64)
        .sum::<u64>()
        .saturating_mul(settings.n_steps());
    let runs = detach_interruptible(py, robot_steps, |cancel| {
        run_teams(&teams, &settings, threads, cancel)
    })?
    .map_err(|e| to_pyerr(py, e))?;
    let (trajectory, team_trajectory) = match settings.record_every {
        Some(_) => (
            Some(trajectory_columns(py, &teams, &runs)?),
            Some(team_trajectory_columns(py, &teams, &runs)?),
        ),
        None => (None, None),
    };
    Ok((
        summary_columns(py, &teams, &runs)?,
        robot_columns(py, &teams, &runs)?,
        switch_columns(py, &teams, &runs)?,
        trajectory,
        team_trajectory,
    ))
}

fn summary_columns<'py>(
    py: Python<'py>,
    teams: &[Team],
    runs: &[TeamRun],
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let o = || runs.iter().map(|r| &r.outcome);
    column!(d, py, "team", teams.iter().map(|t| t.id));
    column!(d, py, "n", teams.iter().map(|t| t.n() as i64));
    column!(
        d,
        py,
        "first_row",
        teams
            .iter()
            .map(|t| { t.members.iter().map(|m| m.row).min().unwrap_or(0) as i64 })
    );
    column!(d, py, "sigma", o().map(|o| i64::from(o.sigma)));
    column!(d, py, "p_e_norm", o().map(|o| o.measures.p_e_norm));
    column!(d, py, "theta_e_norm", o().map(|o| o.measures.theta_e_norm));
    column!(d, py, "phi_v", o().map(|o| o.measures.phi_v));
    column!(d, py, "phi_w", o().map(|o| o.measures.phi_w));
    column!(d, py, "kappa_v", o().map(|o| o.measures.kappa_v));
    column!(d, py, "dist", o().map(|o| o.dist));
    column!(d, py, "n_switch", o().map(|o| o.n_switch as i64));
    column!(
        d,
        py,
        "n_switch_inside",
        o().map(|o| o.n_switch_inside as i64)
    );
    column!(d, py, "t_last_switch", o().map(|o| o.t_last_switch));
    column!(d, py, "t_enter", o().map(|o| o.t_enter));
    column!(d, py, "c_m", o().map(|o| o.c_m));
    column!(d, py, "kappa_max", o().map(|o| o.kappa_max));
    column!(d, py, "phi_decreasing", o().map(|o| o.phi_decreasing));
    column!(d, py, "premise_all", o().map(|o| o.premise_all));
    column!(d, py, "ratio_min", o().map(|o| o.ratio_min));
    d.set_item("status", o().map(|o| o.status.as_str()).collect::<Vec<_>>())?;
    Ok(d)
}

/// Every robot of every team, in team then chain order.
fn members(teams: &[Team]) -> impl Iterator<Item = (usize, &Team, usize)> + Clone {
    teams
        .iter()
        .enumerate()
        .flat_map(|(i, t)| (0..t.n()).map(move |k| (i, t, k)))
}

fn robot_columns<'py>(
    py: Python<'py>,
    teams: &[Team],
    runs: &[TeamRun],
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let r = || members(teams);
    column!(d, py, "team", r().map(|(_, t, _)| t.id));
    column!(d, py, "robot", r().map(|(_, _, k)| k as i64));
    column!(d, py, "row", r().map(|(_, t, k)| t.members[k].row as i64));
    for (c, name) in STATE.iter().enumerate() {
        column!(
            d,
            py,
            *name,
            r().map(|(i, t, k)| runs[i].outcome.state[c * t.n() + k])
        );
    }
    Ok(d)
}

fn switch_columns<'py>(
    py: Python<'py>,
    teams: &[Team],
    runs: &[TeamRun],
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let e = || {
        teams
            .iter()
            .zip(runs)
            .flat_map(|(t, r)| r.switches.iter().map(move |s| (t.id, s)))
    };
    column!(d, py, "team", e().map(|(id, _)| id));
    column!(d, py, "i", e().map(|(_, s)| s.i as i64));
    column!(d, py, "k", e().map(|(_, s)| s.k as i64));
    column!(d, py, "t", e().map(|(_, s)| s.t));
    column!(d, py, "sigma", e().map(|(_, s)| i64::from(s.sigma)));
    column!(d, py, "p_e_norm", e().map(|(_, s)| s.measures.p_e_norm));
    column!(
        d,
        py,
        "theta_e_norm",
        e().map(|(_, s)| s.measures.theta_e_norm)
    );
    column!(d, py, "phi_v", e().map(|(_, s)| s.measures.phi_v));
    column!(d, py, "kappa_v", e().map(|(_, s)| s.measures.kappa_v));
    column!(d, py, "dist", e().map(|(_, s)| s.dist));
    column!(d, py, "ratio", e().map(|(_, s)| s.ratio));
    column!(d, py, "premise", e().map(|(_, s)| s.premise));
    Ok(d)
}

/// One row per robot per recorded step, in team, chain and then time order.
fn trajectory_columns<'py>(
    py: Python<'py>,
    teams: &[Team],
    runs: &[TeamRun],
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let p = || {
        members(teams)
            .flat_map(|(i, t, k)| runs[i].trajectory.iter().map(move |s| (t.id, t.n(), k, s)))
    };
    column!(d, py, "team", p().map(|(id, _, _, _)| id));
    column!(d, py, "robot", p().map(|(_, _, k, _)| k as i64));
    column!(d, py, "k", p().map(|(_, _, _, s)| s.k as i64));
    column!(d, py, "t", p().map(|(_, _, _, s)| s.t));
    for (c, name) in STATE.iter().enumerate() {
        column!(d, py, *name, p().map(|(_, n, k, s)| s.state[c * n + k]));
    }
    column!(d, py, "sigma", p().map(|(_, _, _, s)| i64::from(s.sigma)));
    Ok(d)
}

/// One row per team per recorded step: the team-wide quantities.
fn team_trajectory_columns<'py>(
    py: Python<'py>,
    teams: &[Team],
    runs: &[TeamRun],
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let p = || {
        teams
            .iter()
            .zip(runs)
            .flat_map(|(t, r)| r.trajectory.iter().map(move |s| (t.id, s)))
    };
    column!(d, py, "team", p().map(|(id, _)| id));
    column!(d, py, "k", p().map(|(_, s)| s.k as i64));
    column!(d, py, "t", p().map(|(_, s)| s.t));
    column!(d, py, "sigma", p().map(|(_, s)| i64::from(s.sigma)));
    column!(d, py, "p_e_norm", p().map(|(_, s)| s.measures.p_e_norm));
    column!(
        d,
        py,
        "theta_e_norm",
        p().map(|(_, s)| s.measures.theta_e_norm)
    );
    column!(d, py, "phi_v", p().map(|(_, s)| s.measures.phi_v));
    column!(d, py, "phi_w", p().map(|(_, s)| s.measures.phi_w));
    column!(d, py, "kappa_v", p().map(|(_, s)| s.measures.kappa_v));
    Ok(d)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(simulate_team, m)?)?;
    m.add_function(wrap_pyfunction!(validate_team, m)?)?;
    // (name, default, unit, rule, doc, level): passwmr.team's columns and defaults come from these
    let records: Vec<TeamRecord> = TEAM_COLUMNS
        .iter()
        .map(|c| {
            let (name, default, unit, rule, doc) = record(&c.column);
            (name, default, unit, rule, doc, c.level.as_str())
        })
        .collect();
    m.add("TEAM_COLUMNS", records)?;
    Ok(())
}
