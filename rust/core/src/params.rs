//! The robots built from their input columns (the table is columns.rs), and the run-wide
//! settings.

use crate::actuator::Wheels;
use crate::baseline::PolarGains;
use crate::bounds::{cm_bound, kappa_max};
use crate::columns::{COLUMNS, Rule, column};
use crate::control::{ControlLaw, Gains};
pub use crate::controller::Controller;
use crate::error::Error;
pub use crate::events::Switching;
use crate::model::{Plant, State};
use crate::potential::Potential;
use crate::potential::Quadratic;
use crate::sensor::Sensor;
use crate::sphere_world::{SphereWorld, World};
use crate::stability::{SwitchingLoop, polar_modes, switching_modes, unstable};
use crate::supervisor::{Reference, Supervisor, SupervisorKind};

/// Run-wide settings of a batch.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    pub dt: f64,
    pub t_end: f64,
    pub supervisor: SupervisorKind,
    pub controller: Controller,
    pub decouple: bool,
    /// Keep at most this many switches of each robot in the log.
    pub log_switches: usize,
    /// Record the state every this many steps (and at t = 0); None records nothing.
    pub record_every: Option<usize>,
    /// Obstacles: the sphere-world potential instead of the quadratic one.
    pub world: Option<World>,
    /// theta_sigma switched by `supervisor`, or turning at omega_r (the "rotating" supervisor).
    pub reference: Reference,
    /// Switches and t_enter at their located instants, or on the grid.
    pub switching: Switching,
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
        if let Some(world) = &self.world {
            world.validate()?;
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
    /// The controller's model of the plant: m_hat, inertia_hat, d_hat resolved.
    pub estimate: Plant,
    pub wheels: Wheels,
    pub sensor: Sensor,
    /// The control period in steps; 0 for continuous control.
    pub n_c: u64,
    pub polar: PolarGains,
    /// The turning rate of theta_ref [rad/s] (the rotating supervisor); NaN where unused.
    pub omega_r: f64,
}

impl Robot {
    pub fn theta_sigma(&self, sigma: u8) -> f64 {
        self.theta[usize::from(sigma - 1)]
    }

    pub fn control_law(&self, decouple: bool) -> ControlLaw {
        ControlLaw {
            plant: self.plant,
            estimate: self.estimate,
            gains: self.gains,
            potential: self.potential,
            decouple,
        }
    }

    /// Condition 1)'s threshold with the true mass (as Theorem 1 states it).
    pub fn kappa_max(&self) -> f64 {
        kappa_max(self.gains.b, self.c_m, self.delta_o, self.plant.m)
    }

    /// The supervisor as the controller runs it: its threshold uses the estimate m_hat.
    pub fn supervisor(&self, kind: SupervisorKind, dt: f64) -> Supervisor {
        Supervisor {
            kind,
            kappa_max: kappa_max(self.gains.b, self.c_m, self.delta_o, self.estimate.m),
            level: self.delta_o * self.delta_o,
            delta_m: self.delta_m,
            n_d: (self.tau_d / dt).round() as u64,
        }
    }
}

/// The number of robots n of the columns: every one of [`COLUMNS`] is there, each of n values or
/// of one (a default or a scalar, which holds for every robot, not copied n times).
pub fn batch_len(columns: &[&[f64]]) -> Result<usize, Error> {
    if columns.len() != COLUMNS.len() {
        return Err(Error::InvalidSetting {
            name: "columns",
            value: columns.len().to_string(),
            reason: format!("expected the {} columns {:?}", COLUMNS.len(), names()),
        });
    }
    let n = columns.iter().map(|c| c.len()).max().unwrap_or(0);
    for (entry, values) in COLUMNS.iter().zip(columns) {
        let name = entry.name;
        if values.len() != n && values.len() != 1 {
            return Err(Error::InvalidSetting {
                name: "columns",
                value: format!("{name} has {} values", values.len()),
                reason: format!("every column must have 1 or {n} values"),
            });
        }
    }
    Ok(n)
}

fn names() -> Vec<&'static str> {
    COLUMNS.iter().map(|c| c.name).collect()
}

/// `at(j)` is a robot's value of column j; `get!(at, "x0")` its value of x0, the column's index
/// a constant (no name is looked up per robot).
macro_rules! get {
    ($at:ident, $name:literal) => {
        $at(const { column($name) })
    };
}

/// Validate the columns (each of length n, in the order of [`COLUMNS`]) and build the robots.
/// The first offending value is reported by column, robot index and value.
pub fn robots_from_columns(columns: &[&[f64]], settings: &Settings) -> Result<Vec<Robot>, Error> {
    settings.validate()?;
    let n = batch_len(columns)?;
    let rotating =
        settings.reference == Reference::Rotating && settings.controller == Controller::Switching;
    for (entry, values) in COLUMNS.iter().zip(columns) {
        // the column's rule, looked up once, not at every value
        let (field, rule) = (entry.name, entry.rule);
        // a turning rate is needed only under the rotating supervisor, which the rule cannot see
        let needs_rate = rotating && rule == Rule::Rate;
        for (robot, &value) in values.iter().enumerate() {
            if let Some(reason) = rule.broken(value, settings.dt) {
                return Err(Error::InvalidValue {
                    field,
                    robot,
                    value,
                    reason: reason.into_owned(),
                });
            }
            if needs_rate && !(value.is_finite() && value != 0.0) {
                return Err(Error::InvalidValue {
                    field,
                    robot,
                    value,
                    reason: "the rotating supervisor needs a turning rate, finite and != 0 [rad/s]"
                        .to_string(),
                });
            }
        }
    }
    (0..n)
        .map(|i| {
            let at = |j: usize| {
                let values = columns[j];
                values[if values.len() == 1 { 0 } else { i }]
            };
            let robot = Robot {
                initial: State::from([
                    get!(at, "x0"),
                    get!(at, "y0"),
                    get!(at, "theta0"),
                    get!(at, "v0"),
                    get!(at, "w0"),
                ]),
                sigma0: get!(at, "sigma0") as u8,
                plant: Plant {
                    m: get!(at, "m"),
                    inertia: get!(at, "inertia"),
                    d: get!(at, "d"),
                },
                gains: Gains {
                    b: get!(at, "b"),
                    b_w: get!(at, "b_w"),
                    k_w: get!(at, "k_w"),
                },
                potential: Quadratic {
                    k_v: get!(at, "k_v"),
                    x_d: get!(at, "x_d"),
                    y_d: get!(at, "y_d"),
                },
                theta: [get!(at, "theta1"), get!(at, "theta2")],
                delta_o: get!(at, "delta_o"),
                delta_m: get!(at, "delta_m"),
                tau_d: get!(at, "tau_d"),
                c_m: resolve_c_m(i, at, settings)?,
                estimate: Plant {
                    m: or_truth(get!(at, "m_hat"), get!(at, "m")),
                    inertia: or_truth(get!(at, "inertia_hat"), get!(at, "inertia")),
                    d: or_truth(get!(at, "d_hat"), get!(at, "d")),
                },
                wheels: Wheels {
                    r: get!(at, "wheel_r"),
                    c: get!(at, "wheel_c"),
                    tau_max: get!(at, "tau_max"),
                },
                sensor: Sensor::new(
                    [
                        get!(at, "noise_x"),
                        get!(at, "noise_y"),
                        get!(at, "noise_theta"),
                        get!(at, "noise_v"),
                        get!(at, "noise_w"),
                    ],
                    get!(at, "noise_seed") as u64,
                ),
                n_c: (get!(at, "t_c") / settings.dt).round() as u64,
                polar: PolarGains {
                    k_rho: get!(at, "k_rho"),
                    k_alpha: get!(at, "k_alpha"),
                    k_beta: get!(at, "k_beta"),
                    k_inner: get!(at, "k_inner"),
                },
                omega_r: get!(at, "omega_r"),
            };
            if let Some(world) = &settings.world {
                in_free_space(world, &robot, i)?;
            }
            check_step(&robot, settings, i)?;
            Ok(robot)
        })
        .collect()
}

/// Refuse robot i if a mode of its loop is outside RK4's stability region at the step
/// (stability.rs). Sampled control (n_c > 0) is exempt: RK4 then integrates the plant under a
/// held input, and a loop that the zero-order hold destabilizes is the physics under study.
fn check_step(robot: &Robot, settings: &Settings, i: usize) -> Result<(), Error> {
    if robot.n_c > 0 {
        return Ok(());
    }
    let (p, e) = (robot.plant, robot.estimate);
    let modes = match settings.controller {
        Controller::Switching => switching_modes(&SwitchingLoop {
            m: p.m,
            inertia: p.inertia,
            b: robot.gains.b,
            k_v: robot.potential.k_v,
            b_w: robot.gains.b_w,
            k_w: robot.gains.k_w,
        }),
        Controller::Polar => polar_modes(
            robot.polar.k_inner,
            e.m / p.m,
            e.inertia / p.inertia,
            robot.polar.k_rho,
            robot.polar.k_alpha,
        ),
    };
    match unstable(&modes, settings.dt) {
        Some((field, value, reason)) => Err(Error::InvalidValue {
            field,
            robot: i,
            value,
            reason,
        }),
        None => Ok(()),
    }
}

/// The start and the goal of a robot must lie in the sphere world's free space.
fn in_free_space(world: &World, robot: &Robot, i: usize) -> Result<(), Error> {
    let p = robot.potential;
    let space = SphereWorld::new(world, p.k_v, p.x_d, p.y_d);
    let points = [
        ("x0", robot.initial[0], robot.initial[1]),
        ("x_d", p.x_d, p.y_d),
    ];
    for (field, x, y) in points {
        let clearance = space.clearance(x, y);
        if clearance <= 0.0 || clearance.is_nan() {
            return Err(Error::InvalidValue {
                field,
                robot: i,
                value: x,
                reason: format!("the point ({x}, {y}) is not in the free space of the world"),
            });
        }
    }
    Ok(())
}

/// An estimate, or the true value where it is NaN.
fn or_truth(estimate: f64, truth: f64) -> f64 {
    if estimate.is_nan() { truth } else { estimate }
}

/// c_m as given, or the bound (15) when the column is NaN.
fn resolve_c_m(robot: usize, at: impl Fn(usize) -> f64, settings: &Settings) -> Result<f64, Error> {
    // The baseline runs no supervisor: nothing needs c_m then.
    let kind = match settings.controller {
        Controller::Switching => settings.supervisor,
        Controller::Polar => SupervisorKind::Dwell,
    };
    let given = get!(at, "c_m");
    if !given.is_nan() {
        return Ok(given);
    }
    if settings.world.is_some() {
        return match kind {
            SupervisorKind::Dwell => Ok(f64::NAN),
            SupervisorKind::Theorem | SupervisorKind::Strict => Err(Error::InvalidValue {
                field: "c_m",
                robot,
                value: given,
                reason: "the bound (15) holds for the quadratic potential only: with obstacles, \
                         pass c_m for this robot"
                    .into(),
            }),
        };
    }
    let bound = cm_bound(
        get!(at, "k_v"),
        get!(at, "theta1"),
        get!(at, "theta2"),
        get!(at, "delta_o"),
        get!(at, "delta_m"),
    );
    match (bound > 0.0, kind) {
        (true, _) => Ok(bound),
        (false, SupervisorKind::Dwell) => Ok(f64::NAN),
        (false, SupervisorKind::Theorem | SupervisorKind::Strict) => Err(Error::InvalidValue {
            field: "c_m",
            robot,
            value: given,
            reason: format!(
                "the bound (15) is not positive here (cm_bound = {bound} for theta1 = {}, \
                 theta2 = {}, delta_m/delta_o = {}); pass c_m for this robot",
                get!(at, "theta1"),
                get!(at, "theta2"),
                get!(at, "delta_m") / get!(at, "delta_o"),
            ),
        }),
    }
}
