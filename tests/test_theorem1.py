"""Theorem 1's claims recomputed from the switch log and the trajectory, on each implementation alone.

Nothing here compares the core with the reference (that is test_crosscheck.py): each run is
checked against the paper, under both switching rules. Every logged switch against the state of its
step (the trajectory is recorded at every step): on the grid the logged x, y are the trajectory's at
t_k and kappa_v = m v^2/2 from its v; with located switches the instant lies in its step and x, y
within the step's reach of the trajectory (the state at t* is on no grid point). phi, dist and ratio
follow from x, y with the paper's formulas, the premise (conditions 1) and 2)) from those against
2 b^2 c_m^2 delta_o^2 / m and delta_m. The summary's flags and counts are then recomputed from the
log, and t_enter from the trajectory (on the grid its first state of the final stay in L; located,
the crossing between that state and the one before). For the robots Theorem 1 applies to (c_m > 0 from
(15), the law decoupled) its claims are asserted: the premise at every switch, phi_v strictly
falling from switch to switch outside L, in L for good at the end with at most one switch inside,
theta -> theta_1.
"""

from __future__ import annotations

import functools

import numpy as np
import pandas as pd
import pytest

import passwmr
from passwmr import reference

SIMULATORS = {"core": passwmr.simulate, "reference": reference.simulate}


def theorem_robots(n: int, seed: int) -> dict[str, np.ndarray]:
    """Robots with well-separated submanifolds, masses on both sides of 2 (m v^2/2 differs from
    v^2 either way), d > 0."""
    rng = np.random.default_rng(seed)
    radius, bearing = rng.uniform(0.5, 2.5, n), rng.uniform(-np.pi, np.pi, n)
    return {
        "x0": radius * np.cos(bearing), "y0": radius * np.sin(bearing),
        "theta0": rng.uniform(-np.pi, np.pi, n), "v0": rng.uniform(-0.5, 0.5, n),
        "w0": rng.uniform(-1, 1, n), "sigma0": rng.choice([1.0, 2.0], n),
        "m": rng.uniform(0.5, 4.0, n), "inertia": rng.uniform(0.5, 2.0, n), "d": rng.uniform(0.02, 0.3, n),
        "b": rng.uniform(1.0, 3.0, n), "k_v": rng.uniform(0.5, 3.0, n), "b_w": rng.uniform(1.0, 3.0, n),
        "k_w": rng.uniform(2.0, 6.0, n), "theta1": rng.uniform(-0.3, 0.3, n),
        "theta2": rng.uniform(1.0, 1.8, n), "delta_o": rng.uniform(0.1, 0.3, n),
        "delta_m": rng.uniform(0.005, 0.01, n), "tau_d": rng.uniform(0.0, 1.0, n),
        "x_d": rng.uniform(-0.5, 0.5, n), "y_d": rng.uniform(-0.5, 0.5, n),
    }  # fmt: skip


SWITCHINGS = ("event", "grid")


@functools.cache
def run(impl: str, supervisor: str, switching: str):
    if supervisor == "theorem":
        robots, t_end = theorem_robots(24, seed=19), 45.0
    else:  # short dwells: the premise fails at some switches and phi_v rises between some
        robots, t_end = theorem_robots(16, seed=23), 10.0
        robots["tau_d"] = 0.1 + 0.3 * robots["tau_d"]
    kw = dict(dt=2e-3, t_end=t_end, supervisor=supervisor, log_switches=100_000, record_every=1,
              switching=switching)  # fmt: skip
    return robots, kw, SIMULATORS[impl](robots, **kw)


def recompute(robots, result, dt, switching):
    """The log checked against the trajectory, and the summary's claims recomputed from both."""
    s, sw, tr = result.summary, result.switches, result.trajectory
    r = pd.DataFrame(robots)
    at = sw.merge(tr, on=["robot", "k"], suffixes=("", "_tr"), validate="one_to_one")
    assert len(at) == len(sw)
    p = r.iloc[at["robot"]].reset_index(drop=True)
    np.testing.assert_array_equal(at["sigma"], at["sigma_tr"])  # the trajectory shows the new sigma
    if switching == "grid":  # the switch is at t_k, in the trajectory's state there
        np.testing.assert_array_equal(at["x"], at["x_tr"])
        np.testing.assert_array_equal(at["y"], at["y_tr"])
        np.testing.assert_array_equal(at["t"], at["k"] * dt)
        np.testing.assert_allclose(at["kappa_v"], p["m"] * at["v"] ** 2 / 2, rtol=1e-12)
    else:  # at t* in step k, reached from the state at t_{k-1} at the step's speed
        before = sw.assign(k=sw["k"] - 1).merge(tr, on=["robot", "k"], suffixes=("", "_tr"),
                                                validate="one_to_one")  # fmt: skip
        assert ((before["t_tr"] <= at["t"]) & (at["t"] <= at["t_tr"])).all()
        assert (at["t"] < at["t_tr"]).mean() > 0.9  # located: inside the step, not at its end
        # |v| within the step: at most its larger end's plus |v'| dt (|v'| < 50 on these robots)
        v_max = np.maximum(np.abs(before["v"]), np.abs(at["v"])) + 50 * dt
        reach = np.hypot(at["x"] - before["x_tr"], at["y"] - before["y_tr"])
        assert (reach <= v_max * (at["t"] - before["t_tr"]) + 1e-12).all()
        assert (at["kappa_v"] <= p["m"] * v_max**2 / 2).all()
    ex, ey = at["x"] - p["x_d"], at["y"] - p["y_d"]
    phi = p["k_v"] / 2 * (ex**2 + ey**2)
    kappa_v = at["kappa_v"]
    theta_old = np.where(at["sigma"] == 2, p["theta1"], p["theta2"])  # the signal before the switch
    theta_new = np.where(at["sigma"] == 1, p["theta1"], p["theta2"])
    dist_old = np.abs(ex * np.cos(theta_old) + ey * np.sin(theta_old))
    dist_new = np.abs(ex * np.cos(theta_new) + ey * np.sin(theta_new))
    c_m = s["c_m"].to_numpy()[at["robot"]]
    kappa_max = 2 * p["b"] ** 2 * c_m**2 * p["delta_o"] ** 2 / p["m"]
    np.testing.assert_allclose(at["phi"], phi, rtol=1e-12)
    np.testing.assert_allclose(at["dist"], dist_old, rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(at["ratio"], dist_new / np.sqrt(phi), rtol=1e-9)
    premise = (kappa_v <= kappa_max) & (dist_old <= p["delta_m"])
    # judged on the logged state, located switches too (RK4's state at t*, docs/semantics.md)
    np.testing.assert_array_equal(at["premise"], premise)
    np.testing.assert_allclose(s["kappa_max"], 2 * r["b"] ** 2 * s["c_m"] ** 2 * r["delta_o"] ** 2 / r["m"],
                               rtol=1e-14)  # fmt: skip

    level = (r["delta_o"] ** 2).to_numpy()
    out = {"premise_all": [], "phi_decreasing": [], "n_switch_inside": [], "n_switch": [], "ratio_min": [],
           "t_enter": [], "t_enter_after": [], "sigma_flips": []}  # fmt: skip
    q = r.iloc[tr["robot"]].reset_index(drop=True)
    tr_phi = q["k_v"] / 2 * ((tr["x"].to_numpy() - q["x_d"]) ** 2 + (tr["y"].to_numpy() - q["y_d"]) ** 2)
    tr = tr.assign(inside=tr_phi.to_numpy() <= level[tr["robot"]])
    groups = dict(list(at.assign(phi_re=phi, premise_re=premise, ratio_re=dist_new / np.sqrt(phi))
                       .groupby("robot")))  # fmt: skip
    for i in range(len(r)):
        g = groups.get(i)
        phis = np.array([]) if g is None else g["phi_re"].to_numpy()
        outside = phis > level[i]
        out["premise_all"].append(True if g is None else bool(g["premise_re"].all()))
        out["phi_decreasing"].append(bool(np.all(np.diff(phis[outside]) < 0)))
        out["n_switch_inside"].append(int((~outside).sum()))
        out["n_switch"].append(len(phis))
        out["ratio_min"].append(g["ratio_re"][outside].min() if outside.any() else np.nan)
        sigmas = np.r_[robots["sigma0"][i], [] if g is None else g["sigma"].to_numpy()]
        out["sigma_flips"].append(bool(np.all(np.diff(sigmas) != 0)))
        mine = tr[tr["robot"] == i]
        inside, times = mine["inside"].to_numpy(), mine["t"].to_numpy()
        if not inside[-1]:
            out["t_enter"].append(np.nan)
            out["t_enter_after"].append(np.nan)
        else:
            last_out = np.flatnonzero(~inside)
            first = 0 if len(last_out) == 0 else last_out[-1] + 1
            out["t_enter"].append(times[first])
            out["t_enter_after"].append(times[first - 1] if first > 0 else 0.0)
    got = pd.DataFrame(out)
    for col in ["premise_all", "phi_decreasing", "n_switch_inside", "n_switch"]:
        np.testing.assert_array_equal(s[col], got[col], err_msg=col)
    np.testing.assert_allclose(s["ratio_min"], got["ratio_min"], rtol=1e-12)
    np.testing.assert_array_equal(s["t_enter"].isna(), got["t_enter"].isna())
    if switching == "grid":
        np.testing.assert_array_equal(s["t_enter"], got["t_enter"])
    else:  # the crossing between the last state outside and the first of the final stay inside
        entered = got["t_enter"].notna()
        assert (s["t_enter"][entered] <= got["t_enter"][entered]).all()
        assert (s["t_enter"][entered] >= got["t_enter_after"][entered]).all()
        assert not entered.any() or (s["t_enter"][entered] < got["t_enter"][entered]).any()  # located
    assert got["sigma_flips"].all()
    return got


@pytest.mark.parametrize("switching", SWITCHINGS)
@pytest.mark.parametrize("impl", SIMULATORS)
def test_theorem_1_holds_robot_by_robot_recomputed_from_the_log(impl, switching):
    robots, kw, result = run(impl, "theorem", switching)
    s = result.summary
    bound = passwmr.cm_bound(robots["k_v"], robots["theta1"], robots["theta2"], robots["delta_o"],
                             robots["delta_m"])  # fmt: skip
    assert (bound > 0).all()  # the hypothesis: c_m from (15), and the law decoupled (the default)
    got = recompute(robots, result, kw["dt"], switching)
    assert got["premise_all"].all()
    assert got["phi_decreasing"].all()
    assert (got["n_switch_inside"] <= 1).all()
    assert got["t_enter"].notna().all(), s[got["t_enter"].isna()]
    # theta -> theta_1: where sigma is still 2 at t_end, the one switch inside L is yet to come
    assert ((s["sigma"] == 1) | (got["n_switch_inside"] == 0)).all()
    assert (s["sigma"] == 1).sum() >= len(s) - 2
    theta_sigma = np.where(s["sigma"] == 1, robots["theta1"], robots["theta2"])
    error = np.abs(s["theta"] - theta_sigma)
    assert error.max() < 2e-2 and np.median(error) < 1e-9
    # (13) at every switch outside L, with c_m from (15)
    assert (got["ratio_min"].dropna() >= s["c_m"][got["ratio_min"].notna()]).all()
    # not vacuous: the robots switch outside L, and most enter L by switching
    assert (got["n_switch"] - got["n_switch_inside"]).sum() >= 30
    assert ((got["n_switch"] > 0) & (got["t_enter"] > 0)).sum() >= 16


@pytest.mark.parametrize("switching", SWITCHINGS)
@pytest.mark.parametrize("impl", SIMULATORS)
def test_the_reported_flags_are_the_logs_where_they_can_be_false(impl, switching):
    robots, kw, result = run(impl, "dwell", switching)
    got = recompute(robots, result, kw["dt"], switching)
    assert (~got["phi_decreasing"]).sum() >= 3 and (~got["premise_all"]).sum() >= 3
    if switching == "event":  # its dwell counts in time: tests/test_events.py checks tau_d exactly
        return
    # the dwell on the grid: a switch comes at the first step >= k_last + n_d where condition 3) holds
    sw, tr = result.switches, result.trajectory
    n_d = np.floor(robots["tau_d"] / kw["dt"] + 0.5).astype(int)
    level = robots["delta_o"] ** 2
    for i in range(len(n_d)):
        mine = tr[tr["robot"] == i]
        ex, ey = mine["x"] - robots["x_d"][i], mine["y"] - robots["y_d"][i]
        phi = robots["k_v"][i] / 2 * (ex**2 + ey**2)
        k_last, sigma = 0, robots["sigma0"][i]
        for k, new in zip(sw.loc[sw["robot"] == i, "k"], sw.loc[sw["robot"] == i, "sigma"], strict=True):
            first = max(k_last + n_d[i], k_last + 1)
            c3 = (phi.to_numpy() > level[i]) | (sigma != 1)
            expected = first + int(np.argmax(c3[first:]))
            assert k == expected, (i, k, expected)
            k_last, sigma = k, new
        first = max(k_last + n_d[i], k_last + 1)  # and none after the last: condition 3) fails
        assert not ((phi.to_numpy()[first:] > level[i]) | (sigma != 1)).any(), i
