"""The strict supervisor (docs/falsification.md, "A stricter rule"): condition 4), kappa_v + phi_v
below phi_v at the last switch, makes phi_v decrease strictly over every pair of consecutive
switches and allows at most one switch inside L; the core and the reference run it alike; the
study's counterexamples to Theorem 1's rule are not counterexamples under it."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from robots import max_deviation, random_robots

import passwmr
from passwmr import reference
from passwmr.errors import InvalidInputError
from passwmr.team import simulate_team

STUDY = Path(__file__).parents[1] / "sweeps" / "falsification"


def _condition_4_on_the_log(log: pd.DataFrame) -> tuple[np.ndarray, int]:
    """kappa_v + phi_v < phi_v of the previous switch, at every switch after a robot's first."""
    robot, phi, kappa = log["robot"].to_numpy(), log["phi"].to_numpy(), log["kappa_v"].to_numpy()
    same = robot[1:] == robot[:-1]
    return (kappa[1:] + phi[1:] < phi[:-1])[same], int(same.sum())


def _counterexamples() -> dict[str, np.ndarray]:
    """The robots that broke "phi_v decreasing" under Theorem 1's rule on the grid in the study's
    100,000-robot samples (most break it with located switches too)."""
    fails = pd.concat([pd.read_parquet(p) for p in sorted(STUDY.glob("rate-box-*-grid-fails.parquet"))])
    # columns added since the study (omega_r) take their defaults
    return {k: fails[k].to_numpy(float) for k in passwmr.COLUMNS if k in fails}


@pytest.mark.parametrize("switching", ["event", "grid"])
def test_strict_phi_v_decreases_at_every_switch_and_switches_once_inside(switching):
    robots = _counterexamples()
    kw = dict(dt=1e-3, t_end=5.0, switching=switching, log_switches=4096)
    strict = passwmr.simulate(robots, supervisor="strict", **kw)
    theorem = passwmr.simulate(robots, supervisor="theorem", **kw).summary
    assert (~theorem["phi_decreasing"]).sum() > 20  # Theorem 1's rule breaks the claim on them
    held, pairs = _condition_4_on_the_log(strict.switches)
    assert pairs > 10 and held.all()
    s = strict.summary
    assert s["phi_decreasing"].all() and (s["n_switch_inside"] <= 1).all()
    assert (s["margin_phi_decreasing"] > 0).all() and (s["margin_at_most_one_inside"] > 0).all()
    # 4) binds: it holds back switches that Theorem 1's rule makes
    assert (theorem["n_switch"] > s["n_switch"]).sum() > 20


@pytest.mark.parametrize("switching", ["event", "grid"])
def test_strict_switches_match_the_reference(switching):
    binding = {k: v[:8] for k, v in _counterexamples().items()}
    kw = dict(dt=1e-3, t_end=2.0, supervisor="strict", switching=switching, record_every=100)
    core, ref = passwmr.simulate(binding, **kw), reference.simulate(binding, **kw)
    a, b = core.switches, ref.switches
    assert len(a) == len(b) > 5
    assert (a.robot.to_numpy() == b.robot.to_numpy()).all() and (
        a.sigma.to_numpy() == b.sigma.to_numpy()
    ).all()
    assert max_deviation(a, b, ["t", "x", "y", "phi", "kappa_v", "dist", "ratio"]) < 1e-9
    columns = ["x", "y", "theta", "v", "w", "n_switch", "t_last_switch"]  # none in L by 2 s: no t_enter
    assert max_deviation(core.summary, ref.summary, columns) < 1e-9
    np.testing.assert_allclose(core.summary["effort"], ref.summary["effort"], rtol=1e-12)
    margins = [c for c in core.summary if c.startswith("margin_")]
    np.testing.assert_allclose(core.summary[margins], ref.summary[margins], rtol=0, atol=1e-7)  # inf = inf
    # where 4) never binds (these robots) the switches are Theorem 1's to the bit: both rules locate
    # 1)-3) alike and check them again on the switch's own state
    robots = random_robots(24, 9)
    kw = dict(dt=2e-3, t_end=6.0, switching=switching)
    a = passwmr.simulate(robots, supervisor="strict", **kw).switches
    b = passwmr.simulate(robots, supervisor="theorem", **kw).switches
    assert len(a) == len(b) > 5 and (a.robot.to_numpy() == b.robot.to_numpy()).all()
    np.testing.assert_array_equal(a.t.to_numpy(), b.t.to_numpy())


def test_teams_refuse_the_strict_supervisor_by_name():
    pair = {"team": [0, 0], "x0": [0.0, 1.0], "y0": 0.0, "theta0": 0.0}
    with pytest.raises(InvalidInputError, match=r'^supervisor = "strict": expected "theorem" or "dwell"'):
        simulate_team(pair, t_end=0.01, supervisor="strict")
