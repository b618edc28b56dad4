"""The Python API of simulate: inputs, outputs, memory shape, threads and Ctrl-C."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from ctrl_c import assert_ctrl_c_interrupts

import passwmr
from passwmr._result import SUMMARY_OUTPUTS, SWITCH_COLUMNS, TRAJECTORY_COLUMNS


def random_robots(n: int, seed: int = 0) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    return {
        "x0": rng.uniform(-2, 2, n),
        "y0": rng.uniform(-2, 2, n),
        "theta0": rng.uniform(-np.pi, np.pi, n),
        "b": rng.uniform(0.5, 3, n),
        "theta2": rng.uniform(0.6, 1.5, n),
        "d": rng.uniform(0, 0.3, n),
    }


def test_summary_has_inputs_then_outputs_in_input_order():
    robots = random_robots(5)
    result = passwmr.simulate(robots, t_end=5.0)
    s = result.summary
    inputs = [c for c in passwmr.COLUMNS if c != "c_m"]
    assert list(s.columns) == inputs + list(SUMMARY_OUTPUTS)
    np.testing.assert_array_equal(s["x0"], robots["x0"])
    assert s["n_switch"].dtype == np.int64 and s["premise_all"].dtype == bool
    assert set(s["status"]) == {"ok"}
    assert list(result.switches.columns) == list(SWITCH_COLUMNS)
    assert result.trajectory is None


def test_scalars_broadcast_and_a_dataframe_is_accepted():
    frame = pd.DataFrame({"x0": [1.0, 2.0, 3.0], "y0": 0.5, "theta0": 0.0})
    a = passwmr.simulate(frame, t_end=2.0).summary
    b = passwmr.simulate({"x0": [1.0, 2.0, 3.0], "y0": 0.5, "theta0": 0.0}, t_end=2.0).summary
    pd.testing.assert_frame_equal(a, b)
    assert len(passwmr.simulate({"x0": 1.0, "y0": 0.0, "theta0": 0.0}, t_end=1.0).summary) == 1


def test_switch_log_agrees_with_the_summary_and_is_capped():
    robots = random_robots(20, seed=3)
    full = passwmr.simulate(robots, t_end=20.0, log_switches=1000)
    counts = full.switches.groupby("robot").size().reindex(range(20), fill_value=0)
    np.testing.assert_array_equal(counts.to_numpy(), full.summary["n_switch"].to_numpy())
    t, k = full.switches["t"], full.switches["k"]
    assert ((k - 1) * 1e-3 <= t).all() and (t <= k * 1e-3).all()  # located inside step k
    grid = passwmr.simulate(robots, t_end=20.0, log_switches=1000, switching="grid").switches
    assert (grid["t"] == grid["k"] * 1e-3).all()  # on the grid: at the step's end
    capped = passwmr.simulate(robots, t_end=20.0, log_switches=2)
    assert capped.switches.groupby("robot")["i"].max().max() <= 2
    pd.testing.assert_frame_equal(capped.summary, full.summary)
    none = passwmr.simulate(robots, t_end=20.0, log_switches=0).switches
    assert len(none) == 0 and list(none.columns) == list(SWITCH_COLUMNS)


def test_trajectory_rows_every_n_steps_from_t0():
    result = passwmr.simulate(random_robots(3), t_end=1.0, dt=1e-2, record_every=10)
    traj = result.trajectory
    assert list(traj.columns) == list(TRAJECTORY_COLUMNS)
    assert len(traj) == 3 * 11
    np.testing.assert_allclose(traj[traj.robot == 0]["t"], np.arange(11) * 0.1)
    last = traj.groupby("robot").tail(1).reset_index(drop=True)
    np.testing.assert_array_equal(last["x"], result.summary["x"])


def test_results_are_bit_identical_for_any_thread_count():
    robots = random_robots(40, seed=9)
    runs = [passwmr.simulate(robots, t_end=10.0, threads=t, supervisor="dwell") for t in (1, 2, None)]
    for other in runs[1:]:
        pd.testing.assert_frame_equal(runs[0].summary, other.summary, check_exact=True)
        pd.testing.assert_frame_equal(runs[0].switches, other.switches, check_exact=True)


def test_a_robot_that_blows_up_is_reported_not_raised():
    # a stiff continuous loop is refused before the run (the step guard); under sampled control
    # (exempt) a gain of 1e200 blows the robot up during the run
    robots = {"x0": [1.0, 1.0], "y0": 0.0, "theta0": 0.0, "k_v": [1.0, 1e200], "t_c": [0.0, 1e-3]}
    s = passwmr.simulate(robots, t_end=1.0, supervisor="dwell").summary
    assert list(s["status"]) == ["ok", "diverged"]
    assert math.isnan(s["t_enter"][1])


def test_cm_bound_broadcasts_and_folds_the_angle():
    # theta1 = 0, theta2 = pi/2: M_1 is the y axis, M_2 the x axis. The worst point of (13) is the
    # corner (delta_m, y) of the strip |x| <= delta_m on L's boundary x^2 + y^2 = 2 delta_o^2/k_v,
    # whose distance to the strip |y| <= delta_m of M_2, over sqrt(phi_v) = delta_o, is the bound.
    corner_y = math.sqrt(2 * 0.1**2 / 1.0 - 0.01**2)
    expected = (corner_y - 0.01) / 0.1
    assert passwmr.cm_bound(1.0, 0.0, math.pi / 2, 0.1, 0.01) == pytest.approx(expected, rel=1e-14)
    angles = np.array([math.pi / 4, 3 * math.pi / 4, math.pi / 4 + 2 * math.pi])
    out = passwmr.cm_bound(1.0, 0.0, angles, 0.1, 0.01)
    assert out.shape == (3,)
    np.testing.assert_allclose(out, out[0], rtol=1e-12)
    assert passwmr.cm_bound(1.0, -math.pi / 2, math.pi / 2, 0.1, 0.01) < 0
    assert math.isnan(passwmr.cm_bound(1.0, 0.0, 1.0, 0.1, 1.0))


def test_ctrl_c_raises_keyboard_interrupt_promptly():
    assert_ctrl_c_interrupts(
        "import passwmr", 'passwmr.simulate({"x0": [1.0] * 64, "y0": 1.0, "theta0": 0.0}, t_end=1e5)'
    )
