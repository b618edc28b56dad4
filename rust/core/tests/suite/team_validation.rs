//! Bad team input is refused, naming the column, the input row, the value, the team and robot;
//! good input is grouped into teams by id and ordered by chain index.

use crate::team_common;

use passwmr_core::SupervisorKind;
use passwmr_core::team::Graph;
use team_common::{Row, settings, teams};

fn message(rows: &[Row], supervisor: SupervisorKind) -> String {
    teams(rows, &settings(supervisor, 1e-3, 1.0), Graph::Chain)
        .unwrap_err()
        .to_string()
}

/// Two robots of team 0 with the second row changed.
fn pair(second: &[(&'static str, f64)]) -> Vec<Row> {
    let mut row: Row = vec![("team", 0.0), ("robot", 1.0)];
    row.extend_from_slice(second);
    vec![vec![("team", 0.0), ("robot", 0.0)], row]
}

#[test]
fn a_team_of_one_is_refused() {
    let rows = vec![
        vec![("team", 4.0), ("robot", 0.0)],
        vec![("team", 4.0), ("robot", 1.0)],
        vec![("team", 5.0), ("robot", 0.0)],
    ];
    assert_eq!(
        message(&rows, SupervisorKind::Theorem),
        "team[2] = 5: team 5 has 1 robot; a team needs n >= 2 robots"
    );
}

#[test]
fn each_bad_value_names_column_row_value_team_and_robot() {
    let cases: [(&[(&str, f64)], &str); 10] = [
        (&[("m", 0.0)], "m[1] = 0: must be > 0 (team 0, robot 1)"),
        (
            &[("inertia", -1.0)],
            "inertia[1] = -1: must be > 0 (team 0, robot 1)",
        ),
        (
            &[("d", -0.1)],
            "d[1] = -0.1: must be >= 0 (team 0, robot 1)",
        ),
        (
            &[("x0", f64::NAN)],
            "x0[1] = NaN: must be finite (team 0, robot 1)",
        ),
        (
            &[("team", 0.5)],
            "team[1] = 0.5: a team id must be an integer",
        ),
        (
            &[("robot", -1.0)],
            "robot[1] = -1: a robot index must be an integer >= 0",
        ),
        (
            &[("robot", 2.0)],
            "robot[1] = 2: team 0 has 2 robots, so its robot indices must be 0..1",
        ),
        (
            &[("robot", 0.0)],
            "robot[1] = 0: team 0 has robot 0 twice (rows 0 and 1)",
        ),
        (
            &[("k_v", 2.0)],
            "k_v[1] = 2: team 0 has k_v = 1 at row 0; a team-level column must be the same on \
             every row of the team",
        ),
        (&[("c_m", -1.0)], "c_m[1] = -1: c_m of (13) must be > 0"),
    ];
    for (second, expected) in cases {
        let got = message(&pair(second), SupervisorKind::Theorem);
        assert!(
            got.starts_with(expected),
            "{got:?} should start with {expected:?}"
        );
    }
    // Team-level columns are checked for their value on every row, too.
    let both: Vec<Row> = (0..2)
        .map(|k| vec![("team", 0.0), ("robot", k as f64), ("k_theta", 0.0)])
        .collect();
    assert_eq!(
        message(&both, SupervisorKind::Theorem),
        "k_theta[0] = 0: must be > 0 (team 0, robot 0)"
    );
}

#[test]
fn coinciding_submanifolds_need_an_explicit_c_m_under_the_theorem_supervisor() {
    let rows: Vec<Row> = (0..3)
        .map(|k| {
            vec![
                ("team", 7.0),
                ("robot", k as f64),
                ("theta1", -std::f64::consts::FRAC_PI_2),
            ]
        })
        .collect();
    let got = message(&rows, SupervisorKind::Theorem);
    assert!(
        got.starts_with("c_m[0] = NaN: the team bound on c_m is not positive"),
        "{got}"
    );
    assert!(got.contains("pass c_m for team 7"), "{got}");
    let dwell = teams(
        &rows,
        &settings(SupervisorKind::Dwell, 1e-3, 1.0),
        Graph::Chain,
    )
    .unwrap();
    assert!(dwell[0].c_m.is_nan() && dwell[0].kappa_max().is_nan());
}

#[test]
fn rows_are_grouped_by_team_id_and_ordered_by_robot_index() {
    let rows = vec![
        vec![("team", 9.0), ("robot", 1.0), ("x0", 91.0)],
        vec![("team", -3.0), ("robot", 0.0), ("x0", -30.0)],
        vec![("team", 9.0), ("robot", 0.0), ("x0", 90.0), ("m", 2.0)],
        vec![("team", -3.0), ("robot", 1.0), ("x0", -31.0)],
        vec![("team", 9.0), ("robot", 2.0), ("x0", 92.0)],
    ];
    let got = teams(
        &rows,
        &settings(SupervisorKind::Theorem, 1e-3, 1.0),
        Graph::Complete,
    )
    .unwrap();
    assert_eq!(got.iter().map(|t| t.id).collect::<Vec<_>>(), [-3, 9]);
    let x0 = |t: usize| {
        got[t]
            .members
            .iter()
            .map(|m| m.initial[0])
            .collect::<Vec<_>>()
    };
    assert_eq!(x0(0), [-30.0, -31.0]);
    assert_eq!(x0(1), [90.0, 91.0, 92.0]);
    assert_eq!(
        got[1].members.iter().map(|m| m.row).collect::<Vec<_>>(),
        [2, 0, 4]
    );
    assert_eq!(got[1].m_min(), 1.0);
    // Coordinate-major state: x of robots 0..n, then y, ...
    let s = got[1].initial_state();
    assert_eq!(&s.as_slice()[0..3], &[90.0, 91.0, 92.0]);
}

#[test]
fn the_team_constants_follow_their_closed_forms() {
    let rows: Vec<Row> = (0..4)
        .map(|k| {
            vec![
                ("team", 0.0),
                ("robot", k as f64),
                ("m", 1.0 + k as f64),
                ("b", 2.0),
            ]
        })
        .collect();
    let s = settings(SupervisorKind::Theorem, 1e-3, 1.0);
    let chain = &teams(&rows, &s, Graph::Chain).unwrap()[0];
    // The chain's bound is the single robot's (15) for the same k_v.
    let single = passwmr_core::bounds::cm_bound(1.0, 0.0, std::f64::consts::FRAC_PI_2, 0.1, 0.01);
    assert_eq!(chain.c_m, single);
    let lambda = 2.0 + 2.0 * (std::f64::consts::PI / 4.0).cos();
    let expected = 2.0 * 4.0 * single * single * 0.01 / (lambda * 1.0);
    assert!((chain.kappa_max() - expected).abs() < 1e-15);
    // The complete graph's potential is stiffer, so its level set is smaller and c_m too.
    let complete = &teams(&rows, &s, Graph::Complete).unwrap()[0];
    assert!(complete.c_m < chain.c_m && complete.c_m > 0.0);
}
