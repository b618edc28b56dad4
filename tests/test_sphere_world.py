"""Obstacles: the sphere-world potential of ref. [14] in the core against the reference, collisions
reported, and the rules that come with a world."""

from __future__ import annotations

import numpy as np
import pytest

import passwmr
from passwmr import InvalidInputError, reference

WORLD = passwmr.SphereWorld(obstacles=((0.8, 0.1, 0.25), (-0.6, 0.7, 0.3)), radius=4.0, kappa=4.0)
STATE = ["x", "y", "theta", "v", "w", "phi", "kappa_v", "effort", "t_enter"]


def free_starts(n: int, seed: int) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    r, a = rng.uniform(1.2, 2.5, 4 * n), rng.uniform(-np.pi, np.pi, 4 * n)
    x, y = r * np.cos(a), r * np.sin(a)
    free = np.ones_like(x, bool)
    for ox, oy, radius in WORLD.obstacles:
        free &= np.hypot(x - ox, y - oy) > radius + 0.15
    x, y = x[free][:n], y[free][:n]
    return {"x0": x, "y0": y, "theta0": rng.uniform(-np.pi, np.pi, n), "d": rng.uniform(0, 0.3, n),
            "b": rng.uniform(1, 3, n), "tau_d": rng.uniform(0.2, 1.0, n), "c_m": 0.5}  # fmt: skip


def max_deviation(a, b, columns):
    x, y = a[columns].to_numpy(float), b[columns].to_numpy(float)
    assert np.array_equal(np.isnan(x), np.isnan(y))
    return float(np.nanmax(np.abs(x - y)))


@pytest.mark.crosscheck
@pytest.mark.parametrize("supervisor", ["theorem", "dwell"])
def test_core_matches_reference_in_a_sphere_world(supervisor):
    robots = free_starts(60, seed=3)
    kw = dict(dt=2e-3, t_end=12.0, supervisor=supervisor, world=WORLD, log_switches=1000)
    core, ref = passwmr.simulate(robots, **kw), reference.simulate(robots, **kw)
    assert core.summary["n_switch"].sum() > 10 and (core.summary["n_switch"] > 0).sum() > 5
    for col in ["robot", "i", "k", "sigma", "premise"]:
        np.testing.assert_array_equal(core.switches[col], ref.switches[col], err_msg=col)
    np.testing.assert_array_equal(core.summary["status"], ref.summary["status"])
    assert max_deviation(core.summary, ref.summary, STATE) <= 1e-9
    assert max_deviation(core.switches, ref.switches, ["x", "y", "phi"]) <= 1e-9
    # dist to the curved M_sigma takes central differences of the gradient (step ~1e-6), which
    # turns the last-bit differences of the two implementations into ~1e-8 relative ones
    for col in ["dist", "ratio"]:
        np.testing.assert_allclose(core.switches[col], ref.switches[col], rtol=1e-6, atol=1e-12)
    np.testing.assert_allclose(core.summary["ratio_min"], ref.summary["ratio_min"], rtol=1e-6)


@pytest.mark.crosscheck
def test_a_robot_driven_into_an_obstacle_is_reported_collided():
    # The polar baseline knows nothing of obstacles: from behind one, facing the goal with the
    # target heading along the line (alpha = vartheta = 0), it drives straight into it.
    robots = {"x0": [1.6, -1.5], "y0": [0.1, -1.5], "theta0": [np.pi, 0.0], "theta1": [np.pi, 0.0],
              "k_rho": 2.0}  # fmt: skip
    kw = dict(dt=2e-3, t_end=10.0, controller="polar", world=WORLD)
    core, ref = passwmr.simulate(robots, **kw).summary, reference.simulate(robots, **kw).summary
    assert list(core["status"]) == ["collided", "ok"] == list(ref["status"])
    assert np.isnan(core["t_enter"][0]) and np.hypot(core["x"][1], core["y"][1]) < 1e-2
    assert max_deviation(core, ref, ["x", "y", "theta", "v", "w", "effort"]) <= 1e-9


def test_the_theorem_supervisor_needs_c_m_and_the_start_must_be_free():
    with pytest.raises(InvalidInputError, match=r"quadratic potential only.*pass c_m"):
        passwmr.simulate({"x0": 2.0, "y0": 0.0, "theta0": 0.0}, t_end=0.01, world=WORLD)
    with pytest.raises(InvalidInputError, match=r"^x0\[0\] = 0.8: the point"):
        passwmr.simulate({"x0": 0.8, "y0": 0.1, "theta0": 0.0, "c_m": 1.0}, t_end=0.01, world=WORLD)
    bad = passwmr.SphereWorld(obstacles=((0.8, 0.1, 0.25), (0.9, 0.1, 0.2)))
    with pytest.raises(InvalidInputError, match="overlap"):
        passwmr.simulate({"x0": 2.0, "y0": 0.0, "theta0": 0.0}, t_end=0.01, supervisor="dwell", world=bad)
    start = {"x0": 2.0, "y0": 0.0, "theta0": 0.0}
    dwell = passwmr.simulate(start, t_end=0.01, supervisor="dwell", world=WORLD)
    assert dwell.summary["c_m"].isna().all()


def test_a_robot_that_jumps_into_an_obstacle_within_one_step_is_collided_not_diverged():
    # 40 m/s towards the obstacle with dt = 0.02: RK4's stages land past its wall within one step.
    robots = {"x0": [1.6], "y0": [0.1], "theta0": [np.pi], "v0": [40.0], "c_m": 0.5}
    for simulate in (passwmr.simulate, reference.simulate):
        s = simulate(robots, dt=0.02, t_end=1.0, supervisor="dwell", world=WORLD).summary
        assert s["status"][0] == "collided"
        assert np.hypot(s["x"][0] - 0.8, s["y"][0] - 0.1) < 0.25  # it stopped inside the obstacle
