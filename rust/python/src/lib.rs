//! passwmr._core: numpy columns in, numpy columns out. Inputs are extracted and validated while
//! attached to the interpreter; the batch then runs detached (see interrupt.rs).

mod errors;
mod interrupt;
mod team;

use std::sync::atomic::{AtomicBool, Ordering};

use numpy::{IntoPyArray, PyReadonlyArray1};
use passwmr_core::sphere_world::{Obstacle, World};
use passwmr_core::supervisor;
use passwmr_core::{
    COLUMNS, Column, Controller, Error, Outcome, Sample, Settings, SwitchRecord, Switching,
    run_columns, validate_columns,
};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use errors::{refused, to_pyerr};
use interrupt::detach_interruptible;

/// Set in a forked child: rayon's global pool did not survive the fork, so runs there build
/// a pool of their own.
static FORKED: AtomicBool = AtomicBool::new(false);

fn setting_error(name: &'static str, value: i64, reason: &str) -> Error {
    Error::InvalidSetting {
        name,
        value: value.to_string(),
        reason: reason.to_string(),
    }
}

fn non_negative(name: &'static str, value: i64) -> Result<usize, Error> {
    usize::try_from(value).map_err(|_| setting_error(name, value, "must be >= 0"))
}

fn positive(name: &'static str, value: Option<i64>) -> Result<Option<usize>, Error> {
    match value {
        Some(v) if v < 1 => Err(setting_error(name, v, "must be >= 1 (or None)")),
        Some(v) => Ok(Some(v as usize)),
        None => Ok(None),
    }
}

/// `"a" or "b"`: the names a setting accepts, as its error lists them.
pub(crate) fn one_of(names: &[&str]) -> String {
    let quoted: Vec<String> = names.iter().map(|n| format!("{n:?}")).collect();
    quoted.join(" or ")
}

/// The run-wide settings, and the thread count (None: all cores).
#[allow(clippy::too_many_arguments)]
pub(crate) fn parse_settings(
    dt: f64,
    t_end: f64,
    supervisor: &str,
    decouple: bool,
    log_switches: i64,
    record_every: Option<i64>,
    threads: Option<i64>,
) -> Result<(Settings, Option<usize>), Error> {
    let (kind, reference) = supervisor::parse(supervisor).ok_or_else(|| Error::InvalidSetting {
        name: "supervisor",
        value: format!("{supervisor:?}"),
        reason: format!("expected {}", one_of(&supervisor::names())),
    })?;
    let settings = Settings {
        dt,
        t_end,
        supervisor: kind,
        controller: Controller::Switching,
        decouple,
        log_switches: non_negative("log_switches", log_switches)?,
        record_every: positive("record_every", record_every)?,
        world: None,
        reference,
        // teams switch on the grid; a robot batch sets its own (settings_of)
        switching: Switching::Grid,
    };
    let mut threads = positive("threads", threads)?;
    if threads.is_none() && FORKED.load(Ordering::Relaxed) {
        threads = std::thread::available_parallelism().ok().map(usize::from);
    }
    Ok((settings, threads))
}

/// A sphere world from {"center": (x, y), "radius": R, "kappa": k, "obstacles": [(x, y, r), ...]}
/// (passwmr.SphereWorld.as_dict).
fn parse_world(world: &Bound<'_, PyDict>) -> PyResult<World> {
    let get = |key: &str| {
        world
            .get_item(key)?
            .ok_or_else(|| refused(world.py(), "world", key.to_string(), "this key is missing"))
    };
    let obstacles: Vec<(f64, f64, f64)> = get("obstacles")?.extract()?;
    Ok(World {
        center: get("center")?.extract()?,
        radius: get("radius")?.extract()?,
        kappa: get("kappa")?.extract()?,
        obstacles: obstacles
            .into_iter()
            .map(|(x, y, r)| Obstacle { x, y, r })
            .collect(),
    })
}

/// Borrow the columns of `table` from the dict built by passwmr._robots.to_columns (or
/// passwmr.team._columns), in the table's order; a key the table does not know is refused by name.
pub(crate) fn extract_columns<'py>(
    columns: &Bound<'py, PyDict>,
    names: impl Iterator<Item = &'static str> + Clone,
) -> PyResult<Vec<PyReadonlyArray1<'py, f64>>> {
    let py = columns.py();
    let arrays = names
        .clone()
        .map(|name| {
            let item = columns
                .get_item(name)?
                .ok_or_else(|| refused(py, name, String::new(), "this input column is missing"))?;
            item.extract::<PyReadonlyArray1<'py, f64>>()
        })
        .collect::<PyResult<Vec<_>>>()?;
    // every column of the table is there: one key more is one the core does not know
    if columns.len() > arrays.len() {
        for key in columns.keys() {
            let key: String = key.extract()?;
            passwmr_core::columns::position(names.clone(), &key).map_err(|e| to_pyerr(py, e))?;
        }
    }
    Ok(arrays)
}

fn robot_columns<'py>(columns: &Bound<'py, PyDict>) -> PyResult<Vec<PyReadonlyArray1<'py, f64>>> {
    extract_columns(columns, COLUMNS.iter().map(|c| c.name))
}

/// A column as Python's passwmr.Column takes it: (name, default or None, unit, rule, doc).
pub(crate) type ColumnRecord = (
    &'static str,
    Option<f64>,
    &'static str,
    &'static str,
    &'static str,
);

pub(crate) fn record(c: &Column) -> ColumnRecord {
    (c.name, c.default, c.unit, c.rule.text(), c.doc)
}

/// The settings of a single-robot batch, parsed while attached.
#[allow(clippy::too_many_arguments)]
fn settings_of(
    dt: f64,
    t_end: f64,
    supervisor: &str,
    controller: &str,
    world: Option<&Bound<'_, PyDict>>,
    switching: &str,
    decouple: bool,
    log_switches: i64,
    record_every: Option<i64>,
    threads: Option<i64>,
) -> PyResult<Result<(Settings, Option<usize>), Error>> {
    let world = world.map(parse_world).transpose()?;
    Ok(parse_settings(
        dt,
        t_end,
        supervisor,
        decouple,
        log_switches,
        record_every,
        threads,
    )
    .and_then(move |(mut settings, threads)| {
        settings.world = world;
        settings.controller =
            Controller::parse(controller).ok_or_else(|| Error::InvalidSetting {
                name: "controller",
                value: format!("{controller:?}"),
                reason: format!("expected {}", one_of(&Controller::names())),
            })?;
        settings.switching = Switching::parse(switching).ok_or_else(|| Error::InvalidSetting {
            name: "switching",
            value: format!("{switching:?}"),
            reason: "expected \"event\" or \"grid\"".into(),
        })?;
        Ok((settings, threads))
    }))
}

/// Borrow the columns' data (a column of one value stays one value). No copy: the run reads them
/// with the interpreter detached while the readonly borrows are held, as numpy's own ufuncs do
/// with the GIL released; writing to these arrays from another thread during the call is the
/// caller's race, as it would be with numpy.
fn borrow<'a>(arrays: &'a [PyReadonlyArray1<'_, f64>]) -> PyResult<Vec<&'a [f64]>> {
    arrays.iter().map(|a| Ok(a.as_slice()?)).collect()
}

/// Check the robots' columns and the settings as simulate would, raising InvalidInputError.
#[pyfunction]
#[pyo3(signature = (columns, dt, t_end, supervisor, log_switches, record_every, threads, controller="switching", world=None, switching="grid"))]
#[allow(clippy::too_many_arguments)]
fn validate(
    py: Python<'_>,
    columns: &Bound<'_, PyDict>,
    dt: f64,
    t_end: f64,
    supervisor: &str,
    log_switches: i64,
    record_every: Option<i64>,
    threads: Option<i64>,
    controller: &str,
    world: Option<&Bound<'_, PyDict>>,
    switching: &str,
) -> PyResult<()> {
    let arrays = robot_columns(columns)?;
    let slices = borrow(&arrays)?;
    let parsed = settings_of(
        dt,
        t_end,
        supervisor,
        controller,
        world,
        switching,
        true,
        log_switches,
        record_every,
        threads,
    )?;
    parsed
        .and_then(|(settings, threads)| validate_columns(&slices, &settings, threads))
        .map_err(|e| to_pyerr(py, e))
}

/// (summary, switches, trajectory) column dictionaries.
type Tables<'py> = (
    Bound<'py, PyDict>,
    Bound<'py, PyDict>,
    Option<Bound<'py, PyDict>>,
);

/// Run the batch; returns (summary, switches, trajectory or None) as dicts of numpy arrays.
#[pyfunction]
#[pyo3(signature = (columns, dt, t_end, supervisor, decouple, log_switches, record_every, threads, controller="switching", world=None, switching="grid"))]
#[allow(clippy::too_many_arguments)]
fn simulate<'py>(
    py: Python<'py>,
    columns: &Bound<'py, PyDict>,
    dt: f64,
    t_end: f64,
    supervisor: &str,
    decouple: bool,
    log_switches: i64,
    record_every: Option<i64>,
    threads: Option<i64>,
    controller: &str,
    world: Option<&Bound<'py, PyDict>>,
    switching: &str,
) -> PyResult<Tables<'py>> {
    let arrays = robot_columns(columns)?;
    let slices = borrow(&arrays)?;
    let (settings, threads) = settings_of(
        dt,
        t_end,
        supervisor,
        controller,
        world,
        switching,
        decouple,
        log_switches,
        record_every,
        threads,
    )?
    .map_err(|e| to_pyerr(py, e))?;
    let robots = slices.iter().map(|c| c.len()).max().unwrap_or(0) as u64;
    let out = detach_interruptible(py, robots.saturating_mul(settings.n_steps()), |cancel| {
        run_columns(&slices, &settings, threads, cancel)
    })?
    .map_err(|e| to_pyerr(py, e))?;
    let trajectory = match settings.record_every {
        Some(_) => Some(trajectory_columns(py, &out.trajectory)?),
        None => None,
    };
    Ok((
        summary_columns(py, &out.outcomes)?,
        switch_columns(py, &out.switches)?,
        trajectory,
    ))
}

/// Gather one field of every item into a numpy array (a move into numpy, no copy).
macro_rules! column {
    ($dict:ident, $py:ident, $name:literal, $iter:expr) => {
        $dict.set_item($name, $iter.collect::<Vec<_>>().into_pyarray($py))?
    };
}

fn summary_columns<'py>(py: Python<'py>, outcomes: &[Outcome]) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let o = || outcomes.iter();
    for (j, name) in ["x", "y", "theta", "v", "w"].iter().enumerate() {
        let values: Vec<f64> = o().map(|o| o.state[j]).collect();
        d.set_item(name, values.into_pyarray(py))?;
    }
    column!(d, py, "sigma", o().map(|o| i64::from(o.sigma)));
    column!(d, py, "phi", o().map(|o| o.phi));
    column!(d, py, "kappa_v", o().map(|o| o.kappa_v));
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
    column!(d, py, "effort", o().map(|o| o.effort));
    column!(d, py, "energy_drift", o().map(|o| o.energy_drift));
    column!(d, py, "t_inaccurate", o().map(|o| o.t_inaccurate));
    let m = || o().map(|o| o.margins);
    column!(
        d,
        py,
        "margin_phi_decreasing",
        m().map(|m| m.phi_decreasing)
    );
    column!(
        d,
        py,
        "margin_at_most_one_inside",
        m().map(|m| m.at_most_one_inside)
    );
    column!(d, py, "margin_premise", m().map(|m| m.premise));
    column!(d, py, "margin_entered", m().map(|m| m.entered));
    column!(d, py, "margin_ratio", m().map(|m| m.ratio));
    column!(d, py, "theta_ref", o().map(|o| o.theta_ref));
    column!(d, py, "n_stop", o().map(|o| o.n_stop as i64));
    column!(d, py, "t_stop", o().map(|o| o.t_stop));
    d.set_item("status", o().map(|o| o.status.as_str()).collect::<Vec<_>>())?;
    Ok(d)
}

fn switch_columns<'py>(
    py: Python<'py>,
    switches: &[(usize, SwitchRecord)],
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let e = || switches.iter();
    column!(d, py, "robot", e().map(|(robot, _)| *robot as i64));
    column!(d, py, "i", e().map(|(_, s)| s.i as i64));
    column!(d, py, "k", e().map(|(_, s)| s.k as i64));
    column!(d, py, "t", e().map(|(_, s)| s.t));
    column!(d, py, "sigma", e().map(|(_, s)| i64::from(s.sigma)));
    column!(d, py, "x", e().map(|(_, s)| s.x));
    column!(d, py, "y", e().map(|(_, s)| s.y));
    column!(d, py, "phi", e().map(|(_, s)| s.phi));
    column!(d, py, "kappa_v", e().map(|(_, s)| s.kappa_v));
    column!(d, py, "dist", e().map(|(_, s)| s.dist));
    column!(d, py, "ratio", e().map(|(_, s)| s.ratio));
    column!(d, py, "premise", e().map(|(_, s)| s.premise));
    Ok(d)
}

fn trajectory_columns<'py>(
    py: Python<'py>,
    samples: &[(usize, Sample)],
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let p = || samples.iter();
    column!(d, py, "robot", p().map(|(robot, _)| *robot as i64));
    column!(d, py, "k", p().map(|(_, s)| s.k as i64));
    column!(d, py, "t", p().map(|(_, s)| s.t));
    for (j, name) in ["x", "y", "theta", "v", "w"].iter().enumerate() {
        let values: Vec<f64> = p().map(|(_, s)| s.state[j]).collect();
        d.set_item(name, values.into_pyarray(py))?;
    }
    column!(d, py, "sigma", p().map(|(_, s)| i64::from(s.sigma)));
    column!(d, py, "phi", p().map(|(_, s)| s.phi));
    column!(d, py, "kappa_v", p().map(|(_, s)| s.kappa_v));
    column!(d, py, "theta_ref", p().map(|(_, s)| s.theta_ref));
    Ok(d)
}

/// The bound (15) on c_m, elementwise over equal-length arrays (passwmr.cm_bound broadcasts).
#[pyfunction]
fn cm_bound<'py>(
    py: Python<'py>,
    k_v: PyReadonlyArray1<'py, f64>,
    theta1: PyReadonlyArray1<'py, f64>,
    theta2: PyReadonlyArray1<'py, f64>,
    delta_o: PyReadonlyArray1<'py, f64>,
    delta_m: PyReadonlyArray1<'py, f64>,
) -> PyResult<Bound<'py, numpy::PyArray1<f64>>> {
    let arrays = [&k_v, &theta1, &theta2, &delta_o, &delta_m].map(|a| a.as_array());
    let n = arrays[0].len();
    if arrays.iter().any(|a| a.len() != n) {
        let lengths = arrays
            .iter()
            .map(|a| a.len().to_string())
            .collect::<Vec<_>>();
        return Err(refused(
            py,
            "cm_bound",
            lengths.join(", "),
            "k_v, theta1, theta2, delta_o and delta_m must have one length",
        ));
    }
    let out: Vec<f64> = (0..n)
        .map(|i| {
            passwmr_core::bounds::cm_bound(
                arrays[0][i],
                arrays[1][i],
                arrays[2][i],
                arrays[3][i],
                arrays[4][i],
            )
        })
        .collect();
    Ok(out.into_pyarray(py))
}

/// Called by os.register_at_fork in the child process.
#[pyfunction]
fn _after_fork() {
    FORKED.store(true, Ordering::Relaxed);
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(validate, m)?)?;
    m.add_function(wrap_pyfunction!(cm_bound, m)?)?;
    m.add_function(wrap_pyfunction!(_after_fork, m)?)?;
    team::register(m)?;
    // the input columns, listed once (by the core): passwmr.COLUMNS and DEFAULTS are built from them
    m.add("COLUMNS", COLUMNS.iter().map(record).collect::<Vec<_>>())?;
    // the names of the controllers and supervisors, listed once (by the core)
    m.add("CONTROLLERS", Controller::names())?;
    m.add("SUPERVISORS", supervisor::names())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
