"""Inputs of simulate, simulate_team and cm_bound that used to be converted silently or crash:
each is refused in one line naming the argument, or kept as given (a DataFrame's index)."""

from __future__ import annotations

import math
import re
import subprocess
import sys
import textwrap

import numpy as np
import pandas as pd
import pytest

import passwmr
from passwmr import InvalidInputError
from passwmr._simulate import MAX_STEPS
from passwmr.errors import OutputTooLargeError, compact_numbers

BASE = {"x0": 1.0, "y0": 0.5, "theta0": 0.3}
TEAM = {"team": [0, 0], "x0": [0.0, 1.0], "y0": 0.0, "theta0": 0.0}


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"decouple": "False"}, "decouple = 'False': expected True or False"),
        ({"decouple": 0}, "decouple = 0: expected True or False"),
        ({"t_end": "0.01"}, "t_end = '0.01': expected a number, got str"),
        ({"dt": True}, "dt = True: expected a number, got bool"),
        ({"dt": 1e-3 + 0j}, "dt = (0.001+0j): expected a number, got complex"),
        ({"log_switches": 1.5}, "log_switches = 1.5: expected an integer"),
        ({"log_switches": "5"}, "log_switches = '5': expected an integer, got str"),
        ({"record_every": 2.5}, "record_every = 2.5: expected an integer"),
        ({"threads": 2**70}, "threads = 1.181e+21: must be <= 1024"),
        ({"threads": 10000}, "threads = 10000: must be <= 1024"),
        ({"log_switches": 2**64}, "log_switches = 1.845e+19: must be <= 9223372036854775807"),
        ({"record_every": -(2**70)}, "record_every = -1180591620717411303424: must be >= 1"),
        ({"t_end": 1e17}, "t_end = 1e+17, dt = 0.001: 1e+20 steps per robot, more than the limit of 1e+10"),
        ({"dt": 1e-320, "t_end": 1.0}, "t_end = 1.0, dt = 1e-320: inf steps per robot"),
    ],
)
def test_a_mistyped_or_huge_setting_is_refused_by_name(change, message):
    for run, robots in ((passwmr.simulate, BASE), (passwmr.simulate_team, TEAM)):
        with pytest.raises(InvalidInputError) as info:
            run(robots, **{"t_end": 0.01, **change})
        assert str(info.value).startswith(message), (run.__name__, str(info.value))


def test_integral_floats_are_taken_as_integers():
    a = passwmr.simulate(BASE, t_end=0.5, log_switches=3.0, record_every=5.0, threads=1.0)
    b = passwmr.simulate(BASE, t_end=0.5, log_switches=3, record_every=5, threads=1)
    pd.testing.assert_frame_equal(a.trajectory, b.trajectory)
    assert len(a.trajectory) == 0.5 / 1e-3 / 5 + 1


@pytest.mark.parametrize(
    ("value", "message"),
    [
        ("1.5", "x0 = '1.5': expected a number, got a string"),
        (["1.5", "2"], "x0: holds strings (<U3); expected numbers"),
        (np.array([1 + 2j]), "x0: holds complex numbers (complex128); expected real numbers"),
        ([1.0, 2j], "x0: holds complex numbers"),
        (np.array(["2024-01-01"], dtype="datetime64[ns]"), "x0: holds dates or times (datetime64[ns])"),
        (np.array([5], dtype="timedelta64[s]"), "x0: holds dates or times (timedelta64[s])"),
        (np.array([1.0, "a"], dtype=object), "x0: holds the string 'a'; expected numbers"),
    ],
)
def test_a_column_of_strings_complex_numbers_or_dates_is_refused(value, message):
    with pytest.raises(InvalidInputError, match="^" + re.escape(message)):
        passwmr.simulate({**BASE, "x0": value}, t_end=0.01)


def test_a_dataframe_column_of_strings_or_dates_is_refused():
    frame = pd.DataFrame({"x0": ["1.0", "2.0"], "y0": 0.0, "theta0": 0.0})
    with pytest.raises(InvalidInputError, match=r"^x0: holds the string '1\.0'"):
        passwmr.simulate(frame, t_end=0.01)
    frame = pd.DataFrame({"x0": pd.to_datetime(["2024-01-01", "2024-01-02"]), "y0": 0.0, "theta0": 0.0})
    with pytest.raises(InvalidInputError, match=r"^x0: holds dates or times \(datetime64"):
        passwmr.simulate(frame, t_end=0.01)


def test_a_dataframe_keeps_its_index_on_the_summary():
    index = pd.Index(["north", "south", "east"], name="site")
    frame = pd.DataFrame({"x0": [1.0, -1.0, 0.5], "y0": [0.5, 0.2, -1.0], "theta0": 0.3}, index=index)
    result = passwmr.simulate(frame, t_end=1.0)
    pd.testing.assert_index_equal(result.summary.index, index)
    plain = passwmr.simulate(frame.reset_index(drop=True), t_end=1.0).summary
    np.testing.assert_array_equal(result.summary["x"].to_numpy(), plain["x"].to_numpy())
    assert set(result.switches["robot"]) <= {0, 1, 2}  # the log numbers input rows, as documented


def test_the_core_s_long_numbers_are_printed_compactly():
    with pytest.raises(InvalidInputError) as info:
        passwmr.simulate({**BASE, "noise_seed": 1e308}, t_end=0.01)
    assert str(info.value).startswith("noise_seed[0] = 1e+308: the noise seed must be a whole number")
    assert len(str(info.value)) < 120
    assert compact_numbers("x = 0." + "0" * 299 + "1 and 12") == "x = 1e-300 and 12"


@pytest.mark.parametrize(
    ("args", "message"),
    [
        ((1.0, 0.0, 1.5, -0.1, 0.01), "delta_o[0] = -0.1: must be > 0"),
        ((0.0, 0.0, 1.5, 0.1, 0.01), "k_v[0] = 0.0: must be > 0"),
        (([1.0, 2.0], 0.0, 1.5, 0.1, [0.01, -1.0]), "delta_m[1] = -1.0: must be >= 0"),
        ((1.0, math.nan, 1.5, 0.1, 0.01), "theta1[0] = nan: must be finite"),
        ((1.0, 0.0, "pi", 0.1, 0.01), "theta2 = 'pi': expected a number, got a string"),
        (([1.0, 2.0], 0.0, [1.0, 1.2, 1.4], 0.1, 0.01), "cm_bound: the arguments do not broadcast"),
    ],
)
def test_cm_bound_validates_its_arguments_like_simulate(args, message):
    with pytest.raises(InvalidInputError, match="^" + re.escape(message)):
        passwmr.cm_bound(*args)
    assert passwmr.cm_bound(1.0, 0.0, math.pi / 2, 0.1, 0.01) == pytest.approx(
        math.sqrt(2)
        * (math.sin(math.pi / 2 - math.asin(0.01 / (math.sqrt(2) * 0.1))) - 0.01 / (math.sqrt(2) * 0.1))
    )


def test_a_step_count_beyond_the_limit_is_refused_before_running():
    assert MAX_STEPS == 10**10
    passwmr.simulate(BASE, dt=1.0, t_end=float(MAX_STEPS) / 1e6)  # 1e4 steps: runs
    with pytest.raises(InvalidInputError, match="more than the limit of 1e\\+10"):
        passwmr.simulate(BASE, dt=1.0, t_end=float(MAX_STEPS) + 1.0)


def test_an_output_too_large_for_memory_is_refused_with_its_estimate_not_an_abort():
    """Under an address-space limit, a trajectory of 2e9 states (about 350 GB) raises a MemoryError
    (OutputTooLargeError) with the estimate; the interpreter lives on."""
    code = textwrap.dedent(
        """
        import resource, numpy as np, passwmr
        resource.setrlimit(resource.RLIMIT_AS, (3 << 30, resource.RLIM_INFINITY))
        try:
            passwmr.simulate({"x0": np.ones(200_000), "y0": 0.5, "theta0": 0.3}, t_end=10.0, record_every=1)
        except MemoryError as exc:
            print(type(exc).__name__, exc)
        print("alive")
        """
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    first, alive = done.stdout.strip().splitlines()
    assert alive == "alive"
    assert first.startswith("OutputTooLargeError the output of 200000 robots over 10000 steps could take")
    assert "trajectory (record_every = 1) 352 GB" in first and "of memory available" in first
    assert issubclass(OutputTooLargeError, MemoryError) and issubclass(
        OutputTooLargeError, passwmr.PasswmrError
    )
