"""The Rust core against the reference integrator: the same switch sequence and final state to 1e-9,
on random robots with d > 0, for each supervisor, with and without decoupling."""

from __future__ import annotations

import numpy as np
import pytest
from robots import max_deviation, random_robots

import passwmr
from passwmr import reference

pytestmark = pytest.mark.crosscheck

TOLERANCE = 1e-9
STATE = ["x", "y", "theta", "v", "w"]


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
