//! A step outside RK4's stability region for a robot's loop is refused by name
//! (docs/semantics.md, "The step against RK4's stability region").

use crate::common;

use passwmr_core::{Error, SupervisorKind};

fn refusal(dt: f64, overrides: &[(&str, f64)]) -> Option<Error> {
    let settings = common::settings(SupervisorKind::Dwell, dt, 1.0);
    let ok = [("x0", 0.1), ("y0", 0.1)];
    common::robots(&[&ok, overrides], &settings).err()
}

#[test]
fn the_fig4_robot_is_refused_past_the_edge_of_the_region_and_runs_inside_it() {
    // the edge, from |R(lambda h)| = 1 for lambda = -53 +- 131.1i: h = 0.019318
    assert!(refusal(0.0193, &common::FIG4).is_none());
    for dt in [0.0194, 0.02, 0.025] {
        match refusal(dt, &common::FIG4) {
            Some(Error::InvalidValue {
                field,
                robot,
                reason,
                ..
            }) => {
                assert_eq!((field, robot), ("k_v", 1), "{reason}");
                assert!(reason.contains("needs dt < 1.9318e-2"), "{reason}");
            }
            other => panic!("dt = {dt}: {other:?}"),
        }
    }
}

#[test]
fn an_overdamped_loop_names_its_damping_and_the_w_loop_its_own_gains() {
    // real modes near -b/m = -3000: the region meets the real axis at -2.785, dt = 9.284e-4
    let damped = [("b", 3000.0), ("k_v", 1.0)];
    assert!(refusal(9.28e-4, &damped).is_none());
    match refusal(9.29e-4, &damped) {
        Some(Error::InvalidValue { field, .. }) => assert_eq!(field, "b"),
        other => panic!("{other:?}"),
    }
    match refusal(0.05, &[("k_w", 1.0e4), ("b_w", 1.0)]) {
        Some(Error::InvalidValue { field, .. }) => assert_eq!(field, "k_w"),
        other => panic!("{other:?}"),
    }
}

#[test]
fn sampled_control_is_exempt() {
    let sampled = [common::FIG4.as_slice(), &[("t_c", 0.05)]].concat();
    assert!(refusal(0.025, &sampled).is_none());
}
