"""Switching instants located inside the step (docs/semantics.md, "Switching instants"): the theorem
supervisor switches at the instant its conditions come to hold, the dwell supervisor exactly tau_d
after the last switch, and t_enter is the crossing of phi_v = delta_o^2; all converge with the step
at RK4's order, while switching="grid" keeps the sampled-data supervisor on the step grid."""

from __future__ import annotations

import numpy as np
import pytest
from robots import max_deviation, random_robots

import passwmr
from passwmr import reference
from passwmr.errors import InvalidInputError


def switch_times(result, robot):
    log = result.switches
    return log.t[log.robot == robot].to_numpy()


def test_theorem_switch_instants_agree_between_dt_2e_3_and_1e_3():
    # issue 12's target: on 400 random robots, n_switch equal for >= 99.5 % and the median over
    # robots of the largest |t_switch(2e-3) - t_switch(1e-3)| <= 1e-5 s (the grid gives dt = 1e-3)
    robots = random_robots(400, 12)
    kw = dict(t_end=10.0, supervisor="theorem", log_switches=10_000)
    coarse, fine = (passwmr.simulate(robots, dt=dt, **kw, switching="event") for dt in (2e-3, 1e-3))
    same = coarse.summary.n_switch.to_numpy() == fine.summary.n_switch.to_numpy()
    assert same.mean() >= 0.995
    largest = [np.abs(switch_times(coarse, i) - switch_times(fine, i)).max()
               for i in np.flatnonzero(same) if fine.summary.n_switch.iloc[i] > 0]  # fmt: skip
    assert len(largest) > 200  # most robots switch: the figure is about switches
    assert np.median(largest) <= 1e-5
    # on the grid the same robots move by the step
    grid = [passwmr.simulate(robots, dt=dt, **kw, switching="grid") for dt in (2e-3, 1e-3)]
    same_grid = grid[0].summary.n_switch.to_numpy() == grid[1].summary.n_switch.to_numpy()
    moved = [np.abs(switch_times(grid[0], i) - switch_times(grid[1], i)).max()
             for i in np.flatnonzero(same_grid) if grid[1].summary.n_switch.iloc[i] > 0]  # fmt: skip
    assert np.median(moved) > 5e-4


def _errors(robots, quantity, dts, dt_ref, **kw):
    """|quantity(dt) - quantity(dt_ref)| per robot and dt, on robots whose n_switch is the same at
    every dt (a changed count is not an error of an instant)."""
    runs = [passwmr.simulate(robots, dt=dt, **kw, switching="event") for dt in (*dts, dt_ref)]
    counts = np.array([r.summary.n_switch.to_numpy() for r in runs])
    same = (counts == counts[-1]).all(axis=0)
    values = np.array([quantity(r) for r in runs])[:, same]
    return np.abs(values[:-1] - values[-1])


@pytest.mark.parametrize("supervisor", ["theorem", "dwell"])
def test_first_switch_instant_converges_at_rk4_order(supervisor):
    # the error of t_1 falls by ~16 per halving of dt (order 4; measured medians 16.1 and 16.2);
    # 12 is asked
    robots = random_robots(120, 5)
    kw = dict(t_end=6.0, supervisor=supervisor, log_switches=1)

    def first_switch(result):
        log = result.switches
        t = np.full(len(result.summary), np.nan)
        t[log.robot.to_numpy()] = log.t.to_numpy()
        return t

    err = _errors(robots, first_switch, (1.6e-2, 8e-3, 4e-3), 5e-4, **kw)
    keep = np.isfinite(err).all(axis=0) & (err[-1] > 1e-12)  # above rounding at the finest dt
    if supervisor == "dwell":  # every instant is k tau_d exactly: there is no error to fall
        assert np.nanmax(err) < 1e-12
        return
    ratios = err[:-1, keep] / err[1:, keep]
    assert keep.sum() >= 10
    assert (np.median(ratios, axis=1) >= 12).all(), np.median(ratios, axis=1)


def test_t_enter_converges_at_rk4_order():
    robots = random_robots(60, 6)
    kw = dict(t_end=10.0, supervisor="theorem", log_switches=0)
    err = _errors(robots, lambda r: r.summary.t_enter.to_numpy(), (1.6e-2, 8e-3, 4e-3), 5e-4, **kw)
    keep = np.isfinite(err).all(axis=0) & (err[-1] > 1e-12)  # robots that start inside L have none
    assert keep.sum() >= 10
    assert (np.median(err[:-1, keep] / err[1:, keep], axis=1) >= 12).all()


def test_dwell_supervisor_switches_exactly_tau_d_apart():
    robots = random_robots(30, 7)
    robots["tau_d"] = np.full(30, 0.3337)  # not a whole number of steps
    result = passwmr.simulate(robots, dt=1e-3, t_end=5.0, supervisor="dwell", switching="event")
    log = result.switches
    assert len(log) > 100
    for _, times in log.groupby("robot").t:
        gaps = np.diff(np.r_[0.0, times.to_numpy()])
        outside = gaps[np.abs(gaps - 0.3337) > 1e-12]
        # a robot inside L with sigma = 1 waits (condition 3)): gaps only ever longer
        assert (outside > 0.3337).all()
    grid = passwmr.simulate(robots, dt=1e-3, t_end=5.0, supervisor="dwell", switching="grid")
    k = grid.switches.t.to_numpy() / 1e-3
    assert np.allclose(k, np.round(k), atol=1e-9, rtol=0)  # on the grid: multiples of dt


@pytest.mark.parametrize("supervisor", ["dwell", "theorem"])
def test_every_located_switch_meets_its_conditions_in_the_state_it_logs(supervisor):
    # located just inside their bounds and checked again on RK4's state at t* (docs/semantics.md):
    # located at equality and judged on the dense output, 2 of these dwell switches 1 -> 2 had
    # phi_v <= delta_o^2 on their own state, i.e. counted as inside L by rounding
    robots = random_robots(400, 12)
    kw = dict(dt=2e-3, t_end=10.0, supervisor=supervisor, log_switches=10_000, switching="event")
    result = passwmr.simulate(robots, **kw)
    sw, s = result.switches, result.summary
    i = sw.robot.to_numpy()
    leaving = sw.sigma.to_numpy() == 2  # the new sigma: 1 -> 2 needs 3) a), phi_v > delta_o^2
    assert leaving.sum() > 100
    assert (sw.phi.to_numpy()[leaving] > robots["delta_o"][i[leaving]] ** 2).all()
    if supervisor == "theorem":  # 1)-2), the premise, on the logged state
        assert (sw.kappa_v.to_numpy() <= s.kappa_max.to_numpy()[i]).all()
        assert (sw.dist.to_numpy() <= robots["delta_m"][i]).all() and sw.premise.all()
        assert len(sw) > 300


def test_the_energy_balance_holds_across_split_steps():
    result = passwmr.simulate(
        random_robots(60, 8), dt=1e-3, t_end=10.0, supervisor="theorem", switching="event"
    )
    assert result.summary.n_switch.sum() > 30
    assert result.summary.energy_drift.max() < 1e-9


@pytest.mark.parametrize("supervisor", ["theorem", "dwell"])
def test_located_switches_match_the_reference(supervisor):
    robots = random_robots(24, 9)
    kw = dict(dt=2e-3, t_end=6.0, supervisor=supervisor, record_every=250, switching="event")
    core, ref = passwmr.simulate(robots, **kw), reference.simulate(robots, **kw)
    a, b = core.switches, ref.switches
    assert len(a) == len(b) > (5 if supervisor == "theorem" else 50)
    assert (a.robot.to_numpy() == b.robot.to_numpy()).all() and (
        a.sigma.to_numpy() == b.sigma.to_numpy()
    ).all()
    assert max_deviation(a, b, ["t", "x", "y", "phi", "kappa_v", "dist", "ratio"]) < 1e-9
    assert (a.premise.to_numpy() == b.premise.to_numpy()).all()
    columns = ["x", "y", "theta", "v", "w", "n_switch", "t_enter", "t_last_switch", "effort", "energy_drift"]
    assert max_deviation(core.summary, ref.summary, columns) < 1e-9
    assert max_deviation(core.trajectory, ref.trajectory, ["t", "x", "y", "v", "sigma"]) < 1e-9
    # located instants lie off the grid
    assert np.abs(a.t.to_numpy() / 2e-3 - np.round(a.t.to_numpy() / 2e-3)).max() > 1e-3


def test_a_robot_s_located_run_does_not_depend_on_its_pack_mates_or_the_threads():
    robots = random_robots(37, 10)  # not a multiple of any pack width
    kw = dict(dt=2e-3, t_end=8.0, supervisor="theorem", record_every=200, switching="event")
    whole = passwmr.simulate(robots, threads=2, **kw)
    assert whole.summary.n_switch.sum() > 20
    one = passwmr.simulate(robots, threads=1, **kw)
    alone = [
        passwmr.simulate({k: v[i : i + 1] for k, v in robots.items()}, threads=1, **kw) for i in (0, 17, 36)
    ]
    for table in ("summary", "switches", "trajectory"):
        assert getattr(whole, table).equals(getattr(one, table))
    for i, run in zip((0, 17, 36), alone, strict=True):
        mine = whole.summary.iloc[[i]].reset_index(drop=True)
        assert mine.drop(columns=[]).equals(run.summary.reset_index(drop=True))
        log = whole.switches[whole.switches.robot == i].drop(columns="robot").reset_index(drop=True)
        assert log.equals(run.switches.drop(columns="robot").reset_index(drop=True))


def test_switching_is_event_or_grid():
    with pytest.raises(InvalidInputError, match="switching"):
        passwmr.simulate(random_robots(2, 1), dt=1e-3, t_end=1.0, switching="sampled")
