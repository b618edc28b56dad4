//! Bad input is refused with the column, the robot index and the value named.

mod common;

use passwmr_core::{Error, SupervisorKind};

fn message(rows: &[&[(&str, f64)]], supervisor: SupervisorKind) -> String {
    let settings = common::settings(supervisor, 1e-3, 1.0);
    common::robots(rows, &settings).unwrap_err().to_string()
}

#[test]
fn each_bad_value_names_column_robot_and_value() {
    let ok: &[(&str, f64)] = &[];
    let cases: [(&[(&str, f64)], &str); 8] = [
        (&[("b", -1.0)], "b[1] = -1: must be > 0"),
        (&[("m", 0.0)], "m[1] = 0: must be > 0"),
        (&[("d", -0.1)], "d[1] = -0.1: must be >= 0"),
        (&[("tau_d", -1.0)], "tau_d[1] = -1: must be >= 0"),
        (
            &[("sigma0", 3.0)],
            "sigma0[1] = 3: the switching signal must be 1 or 2",
        ),
        (&[("x0", f64::NAN)], "x0[1] = NaN: must be finite"),
        (&[("k_v", f64::INFINITY)], "k_v[1] = inf: must be finite"),
        (&[("c_m", -2.0)], "c_m[1] = -2: c_m of (13) must be > 0"),
    ];
    for (row, expected) in cases {
        let got = message(&[ok, row], SupervisorKind::Theorem);
        assert!(
            got.starts_with(expected),
            "{got:?} should start with {expected:?}"
        );
    }
}

#[test]
fn coinciding_submanifolds_need_an_explicit_c_m_under_the_theorem_supervisor() {
    let row: &[(&str, f64)] = &[("theta1", -std::f64::consts::FRAC_PI_2)];
    let got = message(&[row], SupervisorKind::Theorem);
    assert!(
        got.starts_with("c_m[0] = NaN: the bound (15) is not positive"),
        "{got}"
    );
    assert!(got.contains("pass c_m"), "{got}");
    let settings = common::settings(SupervisorKind::Dwell, 1e-3, 1.0);
    let robot = common::robot(row, &settings);
    assert!(robot.c_m.is_nan() && robot.kappa_max().is_nan());
}

#[test]
fn bad_settings_are_refused() {
    let mut settings = common::settings(SupervisorKind::Theorem, 0.0, 1.0);
    assert!(matches!(
        common::robots(&[&[]], &settings),
        Err(Error::InvalidSetting { name: "dt", .. })
    ));
    settings.dt = 1.0;
    settings.t_end = 0.4;
    let err = common::robots(&[&[]], &settings).unwrap_err().to_string();
    assert_eq!(err, "t_end = 0.4: t_end/dt rounds to 0 steps");
}
