//! The team batch: bit-identical results whatever the thread count, cancellation, divergence as a
//! status, and the measured claims of Theorem 1 carried to p_e space on random teams.

use crate::team_common;

use std::sync::atomic::AtomicBool;

use passwmr_core::Kernel;
use passwmr_core::run::Status;
use passwmr_core::team::{Graph, Team, TeamRun, run_team, run_teams, run_teams_with};
use passwmr_core::{Error, Settings, SupervisorKind};
use team_common::{Row, Stream, random_team, settings, teams};

fn random_teams(n_teams: usize, seed: u64, settings: &Settings, graph: Graph) -> Vec<Team> {
    let mut stream = Stream(seed);
    let mut rows: Vec<Row> = Vec::new();
    for id in 0..n_teams {
        let n = 2 + (stream.next() * 5.0) as usize; // 2..=6
        let shared = [
            ("b", stream.uniform(1.0, 4.0)),
            ("k_v", stream.uniform(0.5, 2.0)),
            ("theta2", stream.uniform(1.2, 1.9)),
            ("tau_d", stream.uniform(0.0, 1.0)),
            ("k_theta", stream.uniform(0.2, 2.0)),
            ("b_w", stream.uniform(1.0, 3.0)),
            ("k_w", stream.uniform(1.0, 4.0)),
        ];
        rows.extend(random_team(&mut stream, id as f64, n, &shared));
    }
    teams(&rows, settings, graph).unwrap()
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let mut s = settings(SupervisorKind::Theorem, 2e-3, 12.0);
    s.record_every = Some(250);
    let batch = random_teams(24, 11, &s, Graph::Complete);
    let cancel = AtomicBool::new(false);
    let one = run_teams(&batch, &s, Some(1), &cancel).unwrap();
    let three = run_teams(&batch, &s, Some(3), &cancel).unwrap();
    let global = run_teams(&batch, &s, None, &cancel).unwrap();
    // Debug prints every float's shortest round-trip form (NaN included), so equal strings mean
    // bit-identical results.
    let bits = |runs: &[TeamRun]| format!("{runs:?}");
    assert_eq!(bits(&one), bits(&three));
    assert_eq!(bits(&one), bits(&global));
    assert!(one.iter().map(|r| r.outcome.n_switch).sum::<u64>() > 10);
}

#[test]
fn a_team_runs_the_same_alone_in_any_pack_and_in_every_kernel() {
    // Teams of 2..=6 robots share packs of SIMD lanes with teams of their size: a team's bits
    // must not depend on its pack mates (alone, or among the batch's), nor on the kernel.
    let mut s = settings(SupervisorKind::Theorem, 2e-3, 8.0);
    s.record_every = Some(400);
    let cancel = AtomicBool::new(false);
    for graph in [Graph::Chain, Graph::Complete] {
        let batch = random_teams(40, 17, &s, graph);
        let bits = |runs: &[TeamRun]| format!("{runs:?}");
        let packed = run_teams(&batch, &s, Some(2), &cancel).unwrap();
        let alone: Vec<TeamRun> = batch
            .iter()
            .map(|t| run_team(t, &s, &cancel).unwrap())
            .collect();
        assert_eq!(bits(&packed), bits(&alone));
        // the second half of the batch alone: other pack mates for every team
        let half = run_teams(&batch[20..], &s, Some(1), &cancel).unwrap();
        assert_eq!(bits(&packed[20..]), bits(&half));
        for kernel in Kernel::available() {
            let runs = run_teams_with(kernel, &batch, &s, Some(2), &cancel).unwrap();
            assert_eq!(bits(&packed), bits(&runs), "kernel {}", kernel.name());
        }
        assert!(packed.iter().map(|r| r.outcome.n_switch).sum::<u64>() > 10);
    }
}

#[test]
fn a_raised_cancel_flag_interrupts_the_batch() {
    let s = settings(SupervisorKind::Theorem, 1e-3, 30.0);
    let batch = random_teams(3, 5, &s, Graph::Chain);
    let cancel = AtomicBool::new(true);
    assert_eq!(
        run_teams(&batch, &s, Some(1), &cancel),
        Err(Error::Interrupted)
    );
    assert!(matches!(
        run_teams(&batch, &s, Some(0), &AtomicBool::new(false)),
        Err(Error::InvalidSetting {
            name: "threads",
            ..
        })
    ));
}

#[test]
fn a_team_whose_state_blows_up_is_diverged_and_the_others_run_on() {
    // RK4 with dt far beyond the stability limit of a stiff spring: the state overflows.
    let s = settings(SupervisorKind::Dwell, 0.5, 50.0);
    let mut rows: Vec<Row> = (0..2)
        .map(|k| {
            vec![
                ("team", 0.0),
                ("robot", k as f64),
                ("x0", k as f64),
                ("k_v", 1e4),
            ]
        })
        .collect();
    rows.extend((0..2).map(|k| {
        vec![
            ("team", 1.0),
            ("robot", k as f64),
            ("x0", k as f64),
            ("b", 0.5),
        ]
    }));
    let batch = teams(&rows, &s, Graph::Chain).unwrap();
    let runs = run_teams(&batch, &s, None, &AtomicBool::new(false)).unwrap();
    assert_eq!(runs[0].outcome.status, Status::Diverged);
    assert!(runs[0].outcome.t_enter.is_nan());
    assert!(!runs[0].outcome.state.iter().all(|c| c.is_finite()));
    assert_eq!(runs[1].outcome.status, Status::Ok);
}

#[test]
fn theorem_supervisor_keeps_the_claims_of_theorem_1_in_p_e_space() {
    // Every switch has its premise, phi_bar_v falls from switch to switch outside the level set,
    // at most one switch happens inside, (13) holds where measured, and the dwell is kept.
    for graph in [Graph::Chain, Graph::Complete] {
        let s = settings(SupervisorKind::Theorem, 2e-3, 40.0);
        let batch = random_teams(32, 23, &s, graph);
        let runs = run_teams(&batch, &s, None, &AtomicBool::new(false)).unwrap();
        let mut switched = 0;
        for (team, run) in batch.iter().zip(&runs) {
            let o = &run.outcome;
            let id = team.id;
            switched += o.n_switch;
            assert_eq!(o.status, Status::Ok);
            assert!(o.premise_all, "{graph:?} team {id}");
            assert!(o.phi_decreasing, "{graph:?} team {id}: {:?}", run.switches);
            assert!(o.n_switch_inside <= 1, "{graph:?} team {id}");
            assert!(
                o.ratio_min.is_nan() || o.ratio_min >= o.c_m,
                "{graph:?} team {id}: (13) {o:?}"
            );
            if o.t_enter.is_finite() && o.n_switch_inside == 1 {
                assert_eq!(o.sigma, 1, "the switch inside corrects the heading");
            }
            for pair in run.switches.windows(2) {
                assert_ne!(pair[0].sigma, pair[1].sigma);
                assert!(pair[1].k - pair[0].k >= (team.tau_d / s.dt).round() as u64);
                assert!(pair[0].dist <= team.delta_m && pair[0].measures.kappa_v <= o.kappa_max);
            }
        }
        assert!(
            switched > 40,
            "{graph:?}: the check needs switching teams ({switched})"
        );
    }
}
