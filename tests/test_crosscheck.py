"""The Rust core against the reference integrator: the same switch sequence and final state to 1e-9,
on random robots with d > 0, for each supervisor, with and without decoupling."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

import passwmr
from passwmr import reference

TOLERANCE = 1e-9
STATE = ["x", "y", "theta", "v", "w"]


def random_robots(n: int, seed: int) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    radius, bearing = rng.uniform(0.3, 3.0, n), rng.uniform(-np.pi, np.pi, n)
    return {
        "x0": radius * np.cos(bearing),
        "y0": radius * np.sin(bearing),
        "theta0": rng.uniform(-np.pi, np.pi, n),
        "v0": rng.uniform(-0.5, 0.5, n),
        "w0": rng.uniform(-1, 1, n),
        "sigma0": rng.choice([1.0, 2.0], n),
        "m": rng.uniform(0.5, 2.0, n),
        "inertia": rng.uniform(0.5, 2.0, n),
        "d": rng.uniform(0.05, 0.5, n),
        "b": rng.uniform(0.5, 4.0, n),
        "k_v": rng.uniform(0.5, 3.0, n),
        "b_w": rng.uniform(0.5, 3.0, n),
        "k_w": rng.uniform(0.5, 5.0, n),
        "theta1": rng.uniform(-0.3, 0.3, n),
        "theta2": rng.uniform(0.9, 2.2, n),
        "delta_o": rng.uniform(0.1, 0.3, n),
        "delta_m": rng.uniform(0.005, 0.01, n),
        "tau_d": rng.uniform(0.0, 1.0, n),
        "x_d": rng.uniform(-0.5, 0.5, n),
        "y_d": rng.uniform(-0.5, 0.5, n),
    }


def max_deviation(a: pd.DataFrame, b: pd.DataFrame, columns: list[str]) -> float:
    diff = (a[columns].to_numpy(float) - b[columns].to_numpy(float)).ravel()
    both_nan = np.isnan(a[columns].to_numpy(float)).ravel() & np.isnan(b[columns].to_numpy(float)).ravel()
    return float(np.nanmax(np.where(both_nan, 0.0, np.abs(diff)))) if diff.size else 0.0


@pytest.mark.parametrize("decouple", [True, False])
@pytest.mark.parametrize("supervisor", ["theorem", "dwell"])
def test_core_matches_reference(supervisor, decouple):
    robots = random_robots(120, seed=11 + 2 * (supervisor == "dwell") + decouple)
    kw = dict(dt=2e-3, t_end=16.0, supervisor=supervisor, decouple=decouple, log_switches=1000)
    core, ref = passwmr.simulate(robots, **kw), reference.simulate(robots, **kw)
    cs, rs = core.summary, ref.summary

    # The same switch sequence, robot by robot.
    assert cs["n_switch"].sum() > 100, "the check needs switching robots"
    for col in ["robot", "i", "k", "sigma", "premise"]:
        np.testing.assert_array_equal(core.switches[col], ref.switches[col], err_msg=col)
    for col in ["sigma", "n_switch", "n_switch_inside", "phi_decreasing", "premise_all", "status"]:
        np.testing.assert_array_equal(cs[col], rs[col], err_msg=col)

    # The same numbers to 1e-9.
    floats = [*STATE, "phi", "kappa_v", "t_last_switch", "t_enter", "c_m", "kappa_max", "ratio_min"]
    np.testing.assert_array_equal(cs[floats].isna(), rs[floats].isna())
    assert max_deviation(cs, rs, floats) <= TOLERANCE
    logged = ["t", "x", "y", "phi", "kappa_v", "dist", "ratio"]
    assert max_deviation(core.switches, ref.switches, logged) <= TOLERANCE


def test_trajectories_agree():
    robots = random_robots(10, seed=5)
    kw = dict(dt=2e-3, t_end=6.0, supervisor="dwell", decouple=False, record_every=50)
    core, ref = passwmr.simulate(robots, **kw).trajectory, reference.simulate(robots, **kw).trajectory
    np.testing.assert_array_equal(core[["robot", "k", "sigma"]], ref[["robot", "k", "sigma"]])
    assert max_deviation(core, ref, [*STATE, "phi", "kappa_v"]) <= TOLERANCE
