"""The rotating supervisor (the rotating submanifold of the end of Sec. IV): the core against its
numpy twin (passwmr.rotating) on random robots, the same columns as every run, bit-identity across
threads, the halt on theta_1 + 2 pi n, and the sweep spec that gives omega_r as a distribution."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from robots import max_deviation

import passwmr
from passwmr import presets, reference, rotating
from passwmr.errors import InvalidInputError
from passwmr.sweep import spec as sweep_spec

STATE = ["x", "y", "theta", "v", "w"]
TOLERANCE = 1e-9


def turning_robots(n: int, seed: int) -> dict[str, np.ndarray]:
    """fig5's regime (v much faster than w, docs/presets.md) with random gains, starts and rates of
    either sign: robots that turn, enter L and halt within a few seconds."""
    rng = np.random.default_rng(seed)
    radius, bearing = rng.uniform(0.4, 1.2, n), rng.uniform(-np.pi, np.pi, n)
    k_w = rng.uniform(50.0, 200.0, n)
    return {
        **{k: v for k, v in presets.get("fig5").robots.items() if k not in ("x0", "y0", "theta0")},
        "x0": radius * np.cos(bearing),
        "y0": radius * np.sin(bearing),
        "theta0": rng.uniform(-np.pi, np.pi, n),
        "sigma0": rng.choice([1.0, 2.0], n),
        "b": rng.uniform(150.0, 300.0, n),
        "k_w": k_w,
        "b_w": 2 * np.sqrt(k_w) * rng.uniform(0.7, 1.3, n),
        "theta1": rng.uniform(-np.pi, np.pi, n),
        "omega_r": rng.uniform(3.0, 12.0, n) * rng.choice([-1.0, 1.0], n),
    }


@pytest.mark.crosscheck
def test_core_matches_its_numpy_twin_with_the_same_halts():
    robots = turning_robots(24, seed=4)
    robots["m_hat"] = np.where(np.arange(24) % 3 == 0, 1.2, np.nan)  # estimates in (6), some robots
    robots["tau_max"] = np.where(np.arange(24) % 4 == 1, 30.0, np.inf)  # and a torque limit
    kw = dict(dt=1e-3, t_end=6.0, supervisor="rotating", record_every=100)
    core, twin = passwmr.simulate(robots, **kw), reference.simulate(robots, **kw)
    cs, ts = core.summary, twin.summary
    assert list(cs.columns) == list(ts.columns)
    assert (cs["n_stop"] >= 1).sum() >= 20, "the check needs robots that halt"
    for col in ["n_stop", "n_switch", "sigma", "status", "phi_decreasing", "premise_all"]:
        np.testing.assert_array_equal(cs[col], ts[col], err_msg=col)
    # the halts and entries happen in the same steps: the same instants, bit for bit
    for col in ["t_stop", "t_enter", "theta_ref"]:
        np.testing.assert_array_equal(cs[col], ts[col], err_msg=col)
    assert max_deviation(cs, ts, STATE) <= TOLERANCE
    assert max_deviation(cs, ts, ["kappa_v"]) <= TOLERANCE
    for col, scale in (("phi", ts["delta_o"] ** 2), ("effort", ts["effort"])):  # relative: both are large
        assert (np.abs(cs[col] - ts[col]) <= TOLERANCE * scale).all(), col
    for col in ["c_m", "kappa_max", "ratio_min", "energy_drift", "margin_premise", "margin_ratio",
                "margin_phi_decreasing", "margin_at_most_one_inside"]:  # fmt: skip
        np.testing.assert_allclose(cs[col], ts[col], rtol=TOLERANCE, atol=TOLERANCE, err_msg=col)
    ct, tt = core.trajectory, twin.trajectory
    np.testing.assert_array_equal(ct[["robot", "k", "sigma"]], tt[["robot", "k", "sigma"]])
    np.testing.assert_array_equal(ct["theta_ref"], tt["theta_ref"])
    assert max_deviation(ct, tt, STATE) <= TOLERANCE
    assert core.switches.empty and twin.switches.empty


def test_the_reference_halts_on_theta1_plus_whole_turns_and_theta_follows():
    result = passwmr.simulate(turning_robots(16, seed=8), dt=1e-3, t_end=8.0, supervisor="rotating")
    s = result.summary
    halted = np.isfinite(s["t_stop"])
    assert halted.sum() >= 10  # 12 of the 16 by 8 s (measured)
    turns = (s["theta_ref"] - s["theta1"]) / (2 * math.pi)
    np.testing.assert_allclose(turns[halted], np.round(turns[halted]), atol=1e-12)
    # it halts after entering L, within one turn of the reference
    period = 2 * math.pi / s["omega_r"].abs()
    assert ((s["t_stop"] >= s["t_enter"]) & (s["t_stop"] <= s["t_enter"] + period))[halted].all()
    assert (np.abs(s["theta"] - s["theta_ref"])[halted] < 1e-2).all()  # the sweeps' theta_tol
    assert (s["phi"][halted] <= s["delta_o"][halted] ** 2).all()
    assert (s["n_switch"] == 0).all() and result.switches.empty


def test_a_rotating_run_is_bit_identical_for_any_thread_count():
    robots = turning_robots(40, seed=9)
    runs = [passwmr.simulate(robots, t_end=3.0, threads=t, supervisor="rotating", record_every=100)
            for t in (1, 2, None)]  # fmt: skip
    for other in runs[1:]:
        pd.testing.assert_frame_equal(runs[0].summary, other.summary, check_exact=True)
        pd.testing.assert_frame_equal(runs[0].trajectory, other.trajectory, check_exact=True)


def test_the_switching_supervisors_report_their_theta_sigma_as_theta_ref():
    robots = turning_robots(6, seed=2)
    result = passwmr.simulate(robots, t_end=2.0, supervisor="dwell", record_every=100)
    s, tr = result.summary, result.trajectory
    expected = np.where(s["sigma"] == 1, s["theta1"], s["theta2"])
    np.testing.assert_array_equal(s["theta_ref"], expected)
    assert (s["n_stop"] == 0).all() and s["t_stop"].isna().all()
    theta1, theta2 = s["theta1"].to_numpy()[tr["robot"]], s["theta2"].to_numpy()[tr["robot"]]
    np.testing.assert_array_equal(tr["theta_ref"], np.where(tr["sigma"] == 1, theta1, theta2))


def test_a_missing_or_zero_rate_is_refused_by_name():
    robots = {**turning_robots(3, seed=1), "omega_r": [4.0, 0.0, 2.0]}
    for simulate in (passwmr.simulate, rotating.simulate):
        with pytest.raises(InvalidInputError, match=r"omega_r\[1\] = 0: the rotating supervisor needs") as e:
            simulate(
                robots, t_end=0.1, **({"supervisor": "rotating"} if simulate is passwmr.simulate else {})
            )
        assert (e.value.column, e.value.row) == ("omega_r", 1)
    with pytest.raises(InvalidInputError, match=r"omega_r\[0\] = NaN"):
        passwmr.simulate({"x0": 1.0, "y0": 0.0, "theta0": 0.0}, t_end=0.1, supervisor="rotating")
    passwmr.simulate({"x0": 1.0, "y0": 0.0, "theta0": 0.0}, t_end=0.1, supervisor="dwell")  # unread there


def test_a_team_is_refused_the_rotating_supervisor():
    team = passwmr.presets.get("fig6")
    with pytest.raises(InvalidInputError, match=r'^supervisor = "rotating": expected "theorem" or "dwell"'):
        passwmr.simulate_team(team.robots, **{**team.settings, "supervisor": "rotating", "t_end": 0.1})


SPEC = """
[sweep]
samples = 8
supervisor = ["rotating", "dwell"]
t_end = 2.0
[params]
k_v = 2.0e4
b = 220.0
k_w = 100.0
b_w = 20.0
delta_o = 10.0
tau_d = 1.0
omega_r = { dist = "uniform", low = 3.0, high = 9.0 }
[initial]
x0 = { dist = "uniform", low = 0.3, high = 0.8 }
y0 = 0.2
theta0 = 0.0
"""


def test_a_sweep_draws_omega_r_and_runs_the_rotating_arm_on_the_core(tmp_path):
    from passwmr import sweep

    spec = sweep.from_dict(__import__("tomllib").loads(SPEC))
    assert [a.supervisor for a in spec.arm_settings] == ["rotating", "dwell"]
    sweep.run(spec, tmp_path / "out", progress=False)
    robots = sweep.load(tmp_path / "out").robots
    rot = robots[robots["supervisor"] == "rotating"]
    assert rot["omega_r"].between(3.0, 9.0).all() and rot["omega_r"].nunique() == 8
    assert (rot["n_switch"] == 0).all() and (rot["n_stop"] >= 0).all()
    dwell = robots[robots["supervisor"] == "dwell"]
    np.testing.assert_array_equal(dwell["omega_r"], rot["omega_r"])  # the same robots in both arms
    with pytest.raises(InvalidInputError, match=r"needs params\.omega_r"):
        sweep_spec.parse(SPEC.replace('omega_r = { dist = "uniform", low = 3.0, high = 9.0 }', ""))
