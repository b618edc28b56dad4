//! Bad input is refused with the column, the robot index and the value named.

use crate::common;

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

/// A batch of several chunks is checked whole, in parallel pieces, before any robot runs, and the
/// error names the first offending robot in input order, whatever the thread count.
#[test]
fn the_first_bad_robot_of_a_large_batch_is_named() {
    use passwmr_core::columns::column;
    use passwmr_core::{run_columns, validate_columns};
    use std::sync::atomic::AtomicBool;
    let n = 70_000; // more than one chunk of 65,536
    let settings = common::settings(SupervisorKind::Dwell, 1e-3, 1.0);
    let mut columns: Vec<Vec<f64>> = common::defaults().iter().map(|(_, v)| vec![*v]).collect();
    let b = column("b");
    columns[b] = vec![1.0; n];
    columns[b][69_000] = -2.0; // in the second chunk
    columns[b][41_000] = -1.0; // in a later piece of the first
    let slices: Vec<&[f64]> = columns.iter().map(Vec::as_slice).collect();
    let cancel = AtomicBool::new(false);
    for threads in [Some(1), Some(2), None] {
        let got = validate_columns(&slices, &settings, threads).unwrap_err();
        assert!(got.to_string().starts_with("b[41000] = -1"), "{got}");
        let got = run_columns(&slices, &settings, threads, &cancel).unwrap_err();
        assert!(got.to_string().starts_with("b[41000] = -1"), "{got}");
    }
}

/// Columns of unequal lengths are refused by name before any slicing, for runs and checks.
#[test]
fn columns_of_unequal_lengths_are_refused() {
    use passwmr_core::columns::column;
    use passwmr_core::{run_columns, validate_columns};
    use std::sync::atomic::AtomicBool;
    let settings = common::settings(SupervisorKind::Dwell, 1e-3, 1.0);
    let mut columns: Vec<Vec<f64>> = common::defaults().iter().map(|(_, v)| vec![*v]).collect();
    columns[0] = vec![0.0; 10];
    columns[column("y0")] = vec![0.0; 7];
    let slices: Vec<&[f64]> = columns.iter().map(Vec::as_slice).collect();
    let expected = "columns = y0 has 7 values: every column must have 1 or 10 values";
    let got = validate_columns(&slices, &settings, None).unwrap_err();
    assert!(got.to_string().starts_with(expected), "{got}");
    let got = run_columns(&slices, &settings, None, &AtomicBool::new(false)).unwrap_err();
    assert!(got.to_string().starts_with(expected), "{got}");
}
