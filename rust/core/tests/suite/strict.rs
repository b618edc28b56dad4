//! The strict supervisor (docs/falsification.md, "A stricter rule"): condition 4),
//! kappa_v + phi_v < phi_v(t_last), holds at every switch after the first on the state the switch
//! took, so phi_v decreases strictly over all consecutive switches and at most one switch
//! happens inside L, on the grid and with located switches alike.

use crate::common;

use std::sync::atomic::AtomicBool;

use passwmr_core::{Robot, Settings, SupervisorKind, Switching, run_robot};

/// Counterexamples to Theorem 1's rule with located switches, from box-b's 100,000-robot sample
/// (sweeps/falsification): b, b_w, k_w, theta2, tau_d, x0, y0, theta0 of the default study's robot
/// on the fig4 potential.
#[rustfmt::skip]
const BROKEN: [[f64; 8]; 8] = [
    [22.379830918241744, 183.6746863329545, 1880.0690451545968, 0.7152149029056057, 0.043236963406671845, -0.9117740896207434, 0.22684058134760698, -0.36534029640981824],
    [32.235733133557254, 16.304854391415365, 273.01380503221566, 1.006545661013171, 0.013940778523126795, -0.31999426891261545, -0.3950834109762754, -2.480563794594941],
    [12.752889918367794, 149.44802472334575, 786.2704732115689, 1.0849724086294075, 0.03742983631333766, -0.6913799826331027, 0.219710640223487, -0.12762541125846782],
    [50.29670025445096, 190.7782710451238, 1552.474530700602, 1.4734444393065278, 0.015166678560479548, 0.8113748930660876, -0.11680874433387195, -0.27403482587970096],
    [15.602960601480905, 116.11098860705533, 1080.8129942799064, 1.2108230352491582, 0.020527501233029308, 0.8660960710759151, -0.3951935104143403, -0.5263844533950897],
    [34.56314974447983, 166.71905874677415, 2675.7847571854136, 0.7092434813237897, 0.011702717317995227, 0.2269374568982701, -0.5831816982021173, -1.352367801787741],
    [42.65591050134557, 148.0838217814452, 1163.2365484178908, 1.5251259908631982, 0.015684778570565504, 0.7096903167776126, -0.18835535687550584, -0.1177942648377841],
    [13.462952607297824, 191.42961914397839, 1377.5735363853246, 1.3896854565965568, 0.3264699407474887, -1.059367876121336, 0.8496229722971312, -0.5845552946690455],
];

fn broken(settings: &Settings) -> Vec<Robot> {
    let names = ["b", "b_w", "k_w", "theta2", "tau_d", "x0", "y0", "theta0"];
    let fixed = [
        ("k_v", 2.0e4),
        ("delta_o", 10.0),
        ("delta_m", 0.005),
        ("d", 0.05),
    ];
    let rows: Vec<Vec<(&str, f64)>> = BROKEN
        .iter()
        .map(|row| {
            names
                .iter()
                .copied()
                .zip(row.iter().copied())
                .chain(fixed)
                .collect()
        })
        .collect();
    let refs: Vec<&[(&str, f64)]> = rows.iter().map(Vec::as_slice).collect();
    common::robots(&refs, settings).unwrap()
}

#[test]
fn strict_switches_keep_phi_v_decreasing_and_at_most_one_inside() {
    let cancel = AtomicBool::new(false);
    for switching in [Switching::Event, Switching::Grid] {
        let mut strict = common::settings(SupervisorKind::Strict, 1e-3, 5.0);
        strict.switching = switching;
        let theorem = Settings {
            supervisor: SupervisorKind::Theorem,
            ..strict.clone()
        };
        let (mut pairs, mut fewer, mut broke) = (0, 0, 0);
        for robot in &broken(&strict) {
            let run = run_robot(robot, &strict, &cancel).unwrap();
            let log = &run.switches;
            assert_eq!(
                log.len() as u64,
                run.outcome.n_switch,
                "the log keeps every switch"
            );
            for pair in log.windows(2) {
                // 4) on the switch's own state (m_hat = m, no noise: what the supervisor saw)
                assert!(
                    pair[1].kappa_v + pair[1].phi < pair[0].phi,
                    "{switching:?}: {pair:?}"
                );
            }
            assert!(run.outcome.phi_decreasing && run.outcome.n_switch_inside <= 1);
            assert!(run.outcome.margins.phi_decreasing > 0.0);
            pairs += log.len().saturating_sub(1);
            let by_theorem = run_robot(robot, &theorem, &cancel).unwrap().outcome;
            fewer += usize::from(by_theorem.n_switch > run.outcome.n_switch);
            broke += usize::from(!by_theorem.phi_decreasing);
        }
        assert!(pairs >= 4, "{switching:?}: {pairs} pairs of switches");
        if switching == Switching::Event {
            // Theorem 1's rule breaks the claim on them, and 4) holds back its switches
            assert!(
                broke >= 6 && fewer >= 6,
                "{broke} broken, {fewer} held back"
            );
        }
    }
}
