//! The input columns: one table per kind of input (a robot, a team's long table), each entry the
//! column's name, default, rule, unit and one-line doc. Validation runs from these tables, the
//! builders read a column by its index here, and the binding exports them to Python, where
//! `passwmr.COLUMNS`, `passwmr.DEFAULTS` and the docs' tables are derived from them.
//!
//! Adding a column: its entry here, the physics that uses it (the struct that holds it, filled
//! in params.rs), and the reference (python/passwmr/reference.py).

use std::borrow::Cow;
use std::f64::consts::FRAC_PI_2;

use crate::error::Error;

/// What every value of a column must satisfy (docs/semantics.md, "Input columns").
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Rule {
    Finite,
    Positive,
    NonNegative,
    /// > 0, or NaN (an estimate: NaN stands for the true value).
    PositiveOrNan,
    NonNegativeOrNan,
    /// > 0, or +inf (a limit: inf is none).
    PositiveOrInf,
    /// The switching signal: 1 or 2.
    Signal,
    /// c_m of (13): > 0, or NaN for the bound named here.
    Cm(&'static str),
    /// A noise stream: a whole number in [0, 2^53).
    Seed,
    /// A control period: 0 (continuous) or >= dt.
    Period,
    /// A team id: an integer that f64 holds exactly.
    Id,
    /// A robot's place in its team's chain: an integer >= 0.
    Index,
    /// A turning rate: finite, or NaN for none. The rotating supervisor also needs it != 0 and
    /// not NaN, which only the settings tell (params.rs checks it).
    Rate,
}

/// 2^53: integers up to it are exact in f64.
const EXACT: f64 = 9_007_199_254_740_992.0;

fn whole(value: f64) -> bool {
    value.is_finite() && value.fract() == 0.0 && value.abs() <= EXACT
}

impl Rule {
    /// Why `value` breaks the rule (None: it does not), at the step `dt`.
    #[inline]
    pub fn broken(self, value: f64, dt: f64) -> Option<Cow<'static, str>> {
        use Rule::*;
        let nan_ok =
            matches!(self, PositiveOrNan | NonNegativeOrNan | Cm(_) | Rate) && value.is_nan();
        let inf_ok = self == PositiveOrInf && value == f64::INFINITY;
        if !(value.is_finite() || nan_ok || inf_ok) {
            return Some("must be finite".into());
        }
        let reason: &'static str = match self {
            Positive | PositiveOrNan | PositiveOrInf if value <= 0.0 => "must be > 0",
            NonNegative | NonNegativeOrNan | Seed | Period if value < 0.0 => "must be >= 0",
            Signal if value != 1.0 && value != 2.0 => "the switching signal must be 1 or 2",
            Cm(bound) if value <= 0.0 => {
                return Some(format!("c_m of (13) must be > 0 (or NaN for {bound})").into());
            }
            Seed if value.fract() != 0.0 || value >= EXACT => {
                "the noise seed must be a whole number in [0, 2^53)"
            }
            Period if value > 0.0 && value < dt * (1.0 - 1e-9) => {
                "the control period must be 0 (continuous) or >= dt"
            }
            Id if !whole(value) => "a team id must be an integer",
            Index if !(whole(value) && value >= 0.0) => "a robot index must be an integer >= 0",
            _ => return None,
        };
        Some(reason.into())
    }

    /// The rule as the docs' tables state it.
    pub fn text(self) -> &'static str {
        use Rule::*;
        match self {
            Finite => "finite",
            Positive => "> 0",
            NonNegative => ">= 0",
            PositiveOrNan => "> 0 or NaN",
            NonNegativeOrNan => ">= 0 or NaN",
            PositiveOrInf => "> 0 or inf",
            Signal => "1 or 2",
            Cm(_) => "> 0 or NaN",
            Seed => "a whole number in [0, 2^53)",
            Period => "0 or >= dt",
            Id => "an integer",
            Index => "an integer >= 0",
            Rate => "finite or NaN; finite and != 0 under \"rotating\"",
        }
    }
}

/// One input column.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Column {
    pub name: &'static str,
    /// The value of a robot that does not give the column; None: every robot must give it.
    pub default: Option<f64>,
    pub rule: Rule,
    pub unit: &'static str,
    pub doc: &'static str,
}

const fn col(
    name: &'static str,
    default: f64,
    rule: Rule,
    unit: &'static str,
    doc: &'static str,
) -> Column {
    Column {
        name,
        default: Some(default),
        rule,
        unit,
        doc,
    }
}

const fn required(name: &'static str, unit: &'static str, doc: &'static str) -> Column {
    Column {
        name,
        default: None,
        rule: Rule::Finite,
        unit,
        doc,
    }
}

use Rule::*;

/// A robot's input columns, in the order the binding passes them: the paper's, then the
/// robustness options (docs/semantics.md), each off at its default.
#[rustfmt::skip]
pub const COLUMNS: &[Column] = &[
    required("x0", "m", "initial x"),
    required("y0", "m", "initial y"),
    required("theta0", "rad", "initial heading"),
    col("v0", 0.0, Finite, "m/s", "initial forward speed"),
    col("w0", 0.0, Finite, "rad/s", "initial turn rate"),
    col("sigma0", 1.0, Signal, "", "initial switching signal (1 or 2)"),
    col("m", 1.0, Positive, "kg", "mass (D in (2))"),
    col("inertia", 1.0, Positive, "kg m^2", "I = I_c + m d^2 (2)"),
    col("d", 0.0, NonNegative, "m", "centre of mass ahead of the axle (Sec. II)"),
    col("b", 1.0, Positive, "N s/m", "damping gain of the v-loop in (6)"),
    col("k_v", 1.0, Positive, "N/m", "stiffness: phi_v = k_v/2 |p - p_d|^2"),
    col("b_w", 1.0, Positive, "N m s/rad", "damping gain of the heading loop"),
    col("k_w", 1.0, Positive, "N m/rad", "stiffness of the heading loop"),
    col("theta1", 0.0, Finite, "rad", "angle of the normal of M_1 (the final heading)"),
    col("theta2", FRAC_PI_2, Finite, "rad", "angle of the normal of M_2"),
    col("delta_o", 0.1, Positive, "sqrt(J)", "performance bound: the level set L = {phi_v <= delta_o^2}"),
    col("delta_m", 0.01, Positive, "m", "half-width of the strip about M_sigma where condition 2) allows a switch"),
    col("tau_d", 0.0, NonNegative, "s", "dwell time between switches, rounded to n_d = floor(tau_d/dt + 0.5) steps"),
    col("c_m", f64::NAN, Cm("the bound (15)"), "m/sqrt(J)", "the constant of (13); NaN: the bound (15)"),
    col("x_d", 0.0, Finite, "m", "goal x"),
    col("y_d", 0.0, Finite, "m", "goal y"),
    col("m_hat", f64::NAN, PositiveOrNan, "kg", "the controller's estimate of m (NaN: the true value)"),
    col("inertia_hat", f64::NAN, PositiveOrNan, "kg m^2", "the controller's estimate of the inertia (NaN: the true value)"),
    col("d_hat", f64::NAN, NonNegativeOrNan, "m", "the controller's estimate of d (NaN: the true value)"),
    col("tau_max", f64::INFINITY, PositiveOrInf, "N m", "wheel-torque limit (inf: none)"),
    col("wheel_r", 0.1, Positive, "m", "wheel radius r (Sec. II; used with tau_max)"),
    col("wheel_c", 0.2, Positive, "m", "half of the axle length c (Sec. II; used with tau_max)"),
    col("noise_x", 0.0, NonNegative, "m", "standard deviation of the sensor noise on x"),
    col("noise_y", 0.0, NonNegative, "m", "standard deviation of the sensor noise on y"),
    col("noise_theta", 0.0, NonNegative, "rad", "standard deviation of the sensor noise on theta"),
    col("noise_v", 0.0, NonNegative, "m/s", "standard deviation of the sensor noise on v"),
    col("noise_w", 0.0, NonNegative, "rad/s", "standard deviation of the sensor noise on w"),
    col("noise_seed", 0.0, Seed, "", "the robot's noise stream (in a sweep: its robot id unless [params] sets it)"),
    col("t_c", 0.0, Period, "s", "control period of the sampled-data controller (0: continuous)"),
    col("k_rho", 1.0, Positive, "1/s", "baseline gain"),
    col("k_alpha", 3.0, Positive, "1/s", "baseline gain"),
    col("k_beta", 2.0, Positive, "", "baseline gain"),
    col("k_inner", 20.0, Positive, "1/s", "baseline inner velocity-loop gain"),
    col("omega_r", f64::NAN, Rate, "rad/s", "turning rate of theta_ref under supervisor \"rotating\", either sign (NaN: none; the switching supervisors do not read it)"),
];

/// Where a column of a team's long table varies.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Level {
    /// Names the row: its team, or its place in the team's chain.
    Id,
    /// May differ between the robots of a team.
    Robot,
    /// One value per team, repeated on every row of the team.
    Team,
}

impl Level {
    pub fn as_str(self) -> &'static str {
        match self {
            Level::Id => "id",
            Level::Robot => "robot",
            Level::Team => "team",
        }
    }
}

/// One column of a team's long table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TeamColumn {
    pub column: Column,
    pub level: Level,
}

/// A robot's column, as it is in [`COLUMNS`], at a level of the team table.
const fn robot(name: &str, level: Level) -> TeamColumn {
    TeamColumn {
        column: COLUMNS[column(name)],
        level,
    }
}

const fn own(column: Column, level: Level) -> TeamColumn {
    TeamColumn { column, level }
}

/// A team batch's long table (docs/team.md, "Input: the long table"), in the order the binding
/// passes it. The columns a robot has too are that column, rule, default and doc alike.
#[rustfmt::skip]
pub const TEAM_COLUMNS: &[TeamColumn] = &[
    own(Column { name: "team", default: None, rule: Id, unit: "",
                 doc: "integer team id (any integers, need not be contiguous)" }, Level::Id),
    own(Column { name: "robot", default: None, rule: Index, unit: "",
                 doc: "place in the chain, 0..n-1, each exactly once (absent: the input order within the team)" },
        Level::Id),
    robot("x0", Level::Robot),
    robot("y0", Level::Robot),
    robot("theta0", Level::Robot),
    robot("v0", Level::Robot),
    robot("w0", Level::Robot),
    robot("m", Level::Robot),
    robot("inertia", Level::Robot),
    robot("d", Level::Robot),
    robot("sigma0", Level::Team),
    robot("b", Level::Team),
    robot("b_w", Level::Team),
    robot("k_w", Level::Team),
    robot("k_v", Level::Team),
    own(col("k_theta", 1.0, Positive, "N m/rad", "heading coupling gain of the team potential phi_bar_w (16)"),
        Level::Team),
    robot("theta1", Level::Team),
    robot("theta2", Level::Team),
    robot("delta_o", Level::Team),
    robot("delta_m", Level::Team),
    robot("tau_d", Level::Team),
    own(col("c_m", f64::NAN, Cm("the team bound"), "m/sqrt(J)", "the constant of (13) in p_e space; NaN: the team bound"),
        Level::Team),
];

/// The index of a robot's column in [`COLUMNS`]; in a `const` block, found at compile time (a
/// name not in the table indexes past its end: the build fails).
pub const fn column(name: &str) -> usize {
    let mut j = 0;
    while !same(COLUMNS[j].name.as_bytes(), name.as_bytes()) {
        j += 1;
    }
    j
}

/// The index of a column in [`TEAM_COLUMNS`], as [`column`].
pub const fn team_column(name: &str) -> usize {
    let mut j = 0;
    while !same(TEAM_COLUMNS[j].column.name.as_bytes(), name.as_bytes()) {
        j += 1;
    }
    j
}

const fn same(a: &[u8], b: &[u8]) -> bool {
    if a.len() != b.len() {
        return false;
    }
    let mut i = 0;
    while i < a.len() {
        if a[i] != b[i] {
            return false;
        }
        i += 1;
    }
    true
}

/// The index of the column `name` among `names`, or its refusal by name: a column the core does
/// not know is an error, never ignored.
pub fn position<'a>(
    names: impl Iterator<Item = &'a str> + Clone,
    name: &str,
) -> Result<usize, Error> {
    let mut all = names.clone();
    all.position(|c| c == name)
        .ok_or_else(|| Error::UnknownColumn {
            name: name.to_string(),
            known: names.collect::<Vec<_>>().join(", "),
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_column_is_named_once_and_its_default_keeps_its_rule() {
        for (table, names) in [
            ("robots", COLUMNS.iter().collect::<Vec<_>>()),
            ("teams", TEAM_COLUMNS.iter().map(|c| &c.column).collect()),
        ] {
            for (j, c) in names.iter().enumerate() {
                assert_eq!(
                    names.iter().position(|o| o.name == c.name),
                    Some(j),
                    "{table}: {} twice",
                    c.name
                );
                if let Some(default) = c.default {
                    assert_eq!(c.rule.broken(default, 1e-3), None, "{table}: {}", c.name);
                }
                assert!(!c.doc.is_empty(), "{table}: {} has no doc", c.name);
            }
        }
    }

    #[test]
    fn a_shared_column_of_the_team_table_is_the_robots_own() {
        let team = TEAM_COLUMNS[team_column("delta_m")].column;
        assert_eq!(team, COLUMNS[column("delta_m")]);
        assert_ne!(
            TEAM_COLUMNS[team_column("c_m")].column.rule,
            COLUMNS[column("c_m")].rule
        );
    }

    #[test]
    fn an_unknown_column_is_refused_by_name() {
        let names = COLUMNS.iter().map(|c| c.name);
        assert_eq!(position(names.clone(), "tau_d"), Ok(column("tau_d")));
        let err = position(names, "tau").unwrap_err();
        assert!(matches!(&err, Error::UnknownColumn { name, .. } if name == "tau"));
        assert!(
            err.to_string()
                .starts_with("unknown column 'tau'; the columns are x0, y0, theta0,")
        );
    }

    #[test]
    fn the_rules_refuse_as_the_messages_say() {
        assert_eq!(Positive.broken(0.0, 1.0).as_deref(), Some("must be > 0"));
        assert_eq!(PositiveOrNan.broken(f64::NAN, 1.0), None);
        assert_eq!(
            Positive.broken(f64::NAN, 1.0).as_deref(),
            Some("must be finite")
        );
        assert_eq!(PositiveOrInf.broken(f64::INFINITY, 1.0), None);
        assert!(PositiveOrInf.broken(f64::NEG_INFINITY, 1.0).is_some());
        assert_eq!(
            Seed.broken(2.5, 1.0).as_deref().map(|r| &r[..14]),
            Some("the noise seed")
        );
        assert_eq!(Period.broken(0.0, 1.0), None);
        assert!(Period.broken(0.5, 1.0).is_some());
        assert_eq!(Period.broken(1.0, 1.0), None);
        assert_eq!(
            Index.broken(-1.0, 1.0).as_deref(),
            Some("a robot index must be an integer >= 0")
        );
    }
}
