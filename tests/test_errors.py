"""Bad input raises InvalidInputError (a ValueError) naming the column, the robot and the value."""

from __future__ import annotations

import math

import numpy as np
import pytest

import passwmr
from passwmr import InvalidInputError

BASE = {"x0": [1.0, 2.0, 3.0], "y0": 0.0, "theta0": 0.0}


def run(supervisor="theorem", **overrides):
    return passwmr.simulate({**BASE, **overrides}, t_end=0.01, supervisor=supervisor)


@pytest.mark.parametrize(
    ("column", "value", "message"),
    [
        ("b", -1.0, "b[2] = -1: must be > 0"),
        ("m", 0.0, "m[2] = 0: must be > 0"),
        ("inertia", -3.0, "inertia[2] = -3: must be > 0"),
        ("b_w", 0.0, "b_w[2] = 0: must be > 0"),
        ("k_w", 0.0, "k_w[2] = 0: must be > 0"),
        ("k_v", -1.0, "k_v[2] = -1: must be > 0"),
        ("delta_o", 0.0, "delta_o[2] = 0: must be > 0"),
        ("delta_m", 0.0, "delta_m[2] = 0: must be > 0"),
        ("d", -0.5, "d[2] = -0.5: must be >= 0"),
        ("tau_d", -1.0, "tau_d[2] = -1: must be >= 0"),
        ("sigma0", 0.0, "sigma0[2] = 0: the switching signal must be 1 or 2"),
        ("y0", math.nan, "y0[2] = NaN: must be finite"),
        ("theta1", math.inf, "theta1[2] = inf: must be finite"),
        ("c_m", math.inf, "c_m[2] = inf: must be finite"),
    ],
)
def test_bad_value_names_column_robot_and_value(column, value, message):
    values = np.array([1.0, 1.0, value]) if column != "sigma0" else np.array([1.0, 2.0, value])
    with pytest.raises(InvalidInputError) as info:
        run(**{column: values})
    assert str(info.value).startswith(message)
    assert isinstance(info.value, ValueError)


@pytest.mark.parametrize(
    ("setting", "value", "message"),
    [
        ("dt", 0.0, "dt = 0"),
        ("dt", math.nan, "dt = NaN"),
        ("t_end", -1.0, "t_end = -1"),
        ("supervisor", "theorme", 'supervisor = "theorme": expected "theorem" or "dwell" or "strict"'),
        ("log_switches", -1, "log_switches = -1: must be >= 0"),
        ("record_every", 0, "record_every = 0: must be >= 1"),
        ("threads", 0, "threads = 0: must be >= 1"),
    ],
)
def test_bad_setting_is_named(setting, value, message):
    with pytest.raises(InvalidInputError, match="^" + message.replace("(", r"\(")):
        passwmr.simulate(BASE, **{"t_end": 0.01, setting: value})


def test_structural_problems_are_named():
    with pytest.raises(InvalidInputError, match="unknown column 'tau'"):
        passwmr.simulate({**BASE, "tau": 1.0})
    with pytest.raises(InvalidInputError, match="required column 'theta0' is missing"):
        passwmr.simulate({"x0": 1.0, "y0": 1.0})
    with pytest.raises(InvalidInputError, match="y0: has 2 values but x0 has 3"):
        passwmr.simulate({**BASE, "y0": [0.0, 1.0]})


def test_theorem_supervisor_asks_for_c_m_when_the_bound_is_not_positive():
    # The paper's second simulation: theta2 = theta1 + pi, M_1 = M_2.
    with pytest.raises(InvalidInputError, match=r"^c_m\[0\] = NaN: the bound \(15\).*pass c_m"):
        run(theta1=-math.pi / 2, theta2=math.pi / 2)
    assert len(run(theta1=-math.pi / 2, theta2=math.pi / 2, c_m=math.sqrt(2)).summary) == 3
    dwell = run("dwell", theta1=-math.pi / 2, theta2=math.pi / 2).summary
    assert dwell["c_m"].isna().all() and dwell["kappa_max"].isna().all()
