"""The energy balance on the run path (docs/semantics.md, "Energy balance"): its drift measures
RK4's error at the step's own order, flags what a coarse step gets wrong, and is computed alike
by the core and the reference."""

import math

import numpy as np
import pytest
from robots import random_robots

import passwmr
import passwmr.presets
import passwmr.reference


def fig4(dt, run=passwmr.simulate):
    preset = passwmr.presets.get("fig4")
    return run(preset.robots, **{**preset.settings, "dt": dt}).summary.iloc[0]


@pytest.mark.parametrize("run", [passwmr.simulate, passwmr.reference.simulate], ids=["core", "reference"])
def test_the_drift_falls_as_dt_to_the_fourth(run):
    preset = passwmr.presets.get("fig4")
    settings = {**preset.settings, "t_end": 2.0}
    drift = [
        run(preset.robots, **{**settings, "dt": dt}).summary.energy_drift[0] for dt in (4e-3, 2e-3, 1e-3)
    ]
    ratios = [drift[0] / drift[1], drift[1] / drift[2]]
    assert all(12 < r < 20 for r in ratios), (drift, ratios)


def test_fig4_is_trusted_at_fine_steps_and_flagged_at_coarse_ones():
    for dt in (1e-3, 2e-3):
        row = fig4(dt)
        assert row.status == "ok" and math.isnan(row.t_inaccurate) and row.energy_drift < 1e-4
    for dt in (5e-3, 0.019):
        row = fig4(dt)
        assert row.status == "inaccurate" and row.energy_drift > 1e-3
        assert 0 < row.t_inaccurate <= fig4(dt).t_last_switch
    # at 0.019 the count itself is wrong: the flag is not a false alarm
    assert fig4(0.019).n_switch != 36


@pytest.mark.parametrize("switching", ["grid", "event"])
def test_core_and_reference_compute_the_same_balance(switching):
    robots = random_robots(60, seed=3)
    robots["k_v"] = np.geomspace(1, 1e4, 60)  # up to 100 rad/s: the stiffer ones break the balance
    kw = dict(dt=2e-2, t_end=8.0, supervisor="dwell", switching=switching)
    core = passwmr.simulate(robots, **kw).summary
    ref = passwmr.reference.simulate(robots, **kw).summary
    assert (core.status == "inaccurate").any() and (core.status == "ok").any()
    np.testing.assert_array_equal(core.status, ref.status)
    np.testing.assert_allclose(core.energy_drift, ref.energy_drift, rtol=1e-9, atol=1e-12)
    np.testing.assert_array_equal(core.t_inaccurate, ref.t_inaccurate)


@pytest.mark.parametrize(
    "option", [{"noise_x": 1e-3}, {"tau_max": 5.0}, {"t_c": 0.01}], ids=["noise", "saturation", "sampled"]
)
def test_robots_whose_input_is_not_the_law_are_not_checked(option):
    robots = {"x0": [1.0, 1.0], "y0": 0.5, "theta0": 0.0, **{k: [0.0 if k != "tau_max" else math.inf, v]
                                                                for k, v in option.items()}}  # fmt: skip
    s = passwmr.simulate(robots, dt=1e-3, t_end=1.0).summary
    assert s.energy_drift[0] < 1e-9 and math.isnan(s.energy_drift[1])
    assert list(s.status) == ["ok", "ok"]
