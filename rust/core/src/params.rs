//! The per-robot input columns, their validation, and the run-wide settings.

use crate::bounds::{cm_bound, kappa_max};
use crate::control::{ControlLaw, Gains};
use crate::error::Error;
use crate::model::{Plant, State};
use crate::potential::Quadratic;
use crate::supervisor::{Supervisor, SupervisorKind};

/// The input columns, in the order the binding passes them.
pub const COLUMNS: [&str; 21] = [
    "x0", "y0", "theta0", "v0", "w0", "sigma0", "m", "inertia", "d", "b", "k_v", "b_w", "k_w",
    "theta1", "theta2", "delta_o", "delta_m", "tau_d", "c_m", "x_d", "y_d",
];

/// Columns that must be > 0, and those that must be >= 0.
const POSITIVE: [&str; 8] = [
    "m", "inertia", "b", "k_v", "b_w", "k_w", "delta_o", "delta_m",
];
const NON_NEGATIVE: [&str; 2] = ["d", "tau_d"];

/// Run-wide settings of a batch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    pub dt: f64,
    pub t_end: f64,
    pub supervisor: SupervisorKind,
    pub decouple: bool,
    /// Keep at most this many switches of each robot in the log.
    pub log_switches: usize,
    /// Record the state every this many steps (and at t = 0); None records nothing.
    pub record_every: Option<usize>,
}

impl Settings {
    /// n_steps = round(t_end / dt).
    pub fn n_steps(&self) -> u64 {
        (self.t_end / self.dt).round() as u64
    }

    pub fn validate(&self) -> Result<(), Error> {
        let bad = |name, value: f64, reason: &str| Error::InvalidSetting {
            name,
            value: value.to_string(),
            reason: reason.to_string(),
        };
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return Err(bad("dt", self.dt, "the step must be finite and > 0"));
        }
        if !(self.t_end.is_finite() && self.t_end > 0.0) {
            return Err(bad(
                "t_end",
                self.t_end,
                "the horizon must be finite and > 0",
            ));
        }
        if self.n_steps() == 0 {
            return Err(bad("t_end", self.t_end, "t_end/dt rounds to 0 steps"));
        }
        if self.record_every == Some(0) {
            return Err(bad("record_every", 0.0, "must be >= 1 (or None)"));
        }
        Ok(())
    }
}

/// One robot, validated and with its derived constants resolved.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Robot {
    pub initial: State,
    pub sigma0: u8,
    pub plant: Plant,
    pub gains: Gains,
    pub potential: Quadratic,
    /// theta_1 and theta_2, indexed by sigma - 1.
    pub theta: [f64; 2],
    pub delta_o: f64,
    pub delta_m: f64,
    pub tau_d: f64,
    /// c_m as used: the input, or the bound (15); NaN when neither is positive (dwell only).
    pub c_m: f64,
}

impl Robot {
    pub fn theta_sigma(&self, sigma: u8) -> f64 {
        self.theta[usize::from(sigma - 1)]
    }

    pub fn control_law(&self, decouple: bool) -> ControlLaw {
        ControlLaw {
            plant: self.plant,
            gains: self.gains,
            potential: self.potential,
            decouple,
        }
    }

    pub fn kappa_max(&self) -> f64 {
        kappa_max(self.gains.b, self.c_m, self.delta_o, self.plant.m)
    }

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

/// Validate the columns (each of length n, in the order of [`COLUMNS`]) and build the robots.
/// The first offending value is reported by column, robot index and value.
pub fn robots_from_columns(columns: &[&[f64]], settings: &Settings) -> Result<Vec<Robot>, Error> {
    settings.validate()?;
    if columns.len() != COLUMNS.len() {
        return Err(Error::InvalidSetting {
            name: "columns",
            value: columns.len().to_string(),
            reason: format!("expected the {} columns {:?}", COLUMNS.len(), COLUMNS),
        });
    }
    let n = columns[0].len();
    let col = |name: &str| columns[COLUMNS.iter().position(|c| *c == name).unwrap_or(0)];
    for (name, values) in COLUMNS.iter().zip(columns) {
        if values.len() != n {
            return Err(Error::InvalidSetting {
                name: "columns",
                value: format!("{name} has {} values", values.len()),
                reason: format!("every column must have the {n} values of x0"),
            });
        }
        for (robot, &value) in values.iter().enumerate() {
            let fail = |reason: &str| {
                Err(Error::InvalidValue {
                    field: name,
                    robot,
                    value,
                    reason: reason.to_string(),
                })
            };
            let finite = value.is_finite() || (*name == "c_m" && value.is_nan());
            if !finite {
                return fail("must be finite");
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
                return fail("c_m of (13) must be > 0 (or NaN for the bound (15))");
            }
        }
    }
    (0..n)
        .map(|i| {
            let get = |name: &str| col(name)[i];
            let robot = Robot {
                initial: State::from([get("x0"), get("y0"), get("theta0"), get("v0"), get("w0")]),
                sigma0: get("sigma0") as u8,
                plant: Plant {
                    m: get("m"),
                    inertia: get("inertia"),
                    d: get("d"),
                },
                gains: Gains {
                    b: get("b"),
                    b_w: get("b_w"),
                    k_w: get("k_w"),
                },
                potential: Quadratic {
                    k_v: get("k_v"),
                    x_d: get("x_d"),
                    y_d: get("y_d"),
                },
                theta: [get("theta1"), get("theta2")],
                delta_o: get("delta_o"),
                delta_m: get("delta_m"),
                tau_d: get("tau_d"),
                c_m: resolve_c_m(i, get, settings.supervisor)?,
            };
            Ok(robot)
        })
        .collect()
}

/// c_m as given, or the bound (15) when the column is NaN.
fn resolve_c_m(
    robot: usize,
    get: impl Fn(&str) -> f64,
    kind: SupervisorKind,
) -> Result<f64, Error> {
    let given = get("c_m");
    if !given.is_nan() {
        return Ok(given);
    }
    let bound = cm_bound(
        get("k_v"),
        get("theta1"),
        get("theta2"),
        get("delta_o"),
        get("delta_m"),
    );
    match (bound > 0.0, kind) {
        (true, _) => Ok(bound),
        (false, SupervisorKind::Dwell) => Ok(f64::NAN),
        (false, SupervisorKind::Theorem) => Err(Error::InvalidValue {
            field: "c_m",
            robot,
            value: given,
            reason: format!(
                "the bound (15) is not positive here (cm_bound = {bound} for theta1 = {}, \
                 theta2 = {}, delta_m/delta_o = {}); pass c_m for this robot",
                get("theta1"),
                get("theta2"),
                get("delta_m") / get("delta_o"),
            ),
        }),
    }
}
