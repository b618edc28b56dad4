"""A step outside RK4's stability region is refused by name, with attributes a caller can read
(docs/semantics.md: "The step against RK4's stability region")."""

import numpy as np
import pytest

import passwmr
import passwmr.presets
from passwmr.errors import InvalidInputError, PasswmrError


@pytest.mark.parametrize("dt", [0.02, 0.025])
def test_fig4_at_a_coarse_step_is_refused_naming_the_gain_and_the_largest_stable_step(dt):
    preset = passwmr.presets.get("fig4")
    settings = {**preset.settings, "dt": dt}
    with pytest.raises(InvalidInputError) as caught:
        passwmr.simulate(preset.robots, **settings)
    error = caught.value
    assert (error.column, error.row, error.value) == ("k_v", 0, 2.0e4)
    assert "needs dt < 1.9318e-2" in error.reason
    assert "\n" not in str(error)


def test_fig4_just_inside_the_region_runs_and_the_energy_balance_flags_it():
    preset = passwmr.presets.get("fig4")
    out = passwmr.simulate(preset.robots, **{**preset.settings, "dt": 0.019, "t_end": 1.0})
    assert list(out.summary.status) == ["inaccurate"]


def test_a_bad_column_value_carries_its_column_row_and_value():
    with pytest.raises(InvalidInputError) as caught:
        passwmr.simulate({"x0": 1.0, "y0": 0.0, "theta0": 0.0, "b": [1.0, 2.0, -1.0]}, dt=1e-3, t_end=0.01)
    error = caught.value
    assert (error.column, error.row, error.value) == ("b", 2, -1.0)
    assert error.reason == "must be > 0"


def test_the_bindings_own_refusals_are_passwmr_errors():
    from passwmr import _core

    with pytest.raises(PasswmrError) as caught:
        _core.cm_bound(*[np.ones(2)] * 4, np.ones(1))
    assert caught.value.column == "cm_bound"
