"""The shared rules of the sweep figures (passwmr.sweep.plots) that the READMEs' figures rely on:
an axis follows its grid's spacing, every axis has a unit, a vacuous metric is not drawn as 1.0,
an unswept heatmap axis is refused, an incomplete dataset is said."""

from __future__ import annotations

import numpy as np
import pytest

from passwmr import COLUMNS, cli
from passwmr.sweep import load, plots
from passwmr.sweep.spec import PARAMS


@pytest.mark.parametrize(
    "levels, expected",
    [
        ([0.02, 0.05, 0.1, 0.2, 0.4], "log"),
        ([0.05, 0.1, 0.2, 0.35, 0.5, 1, 2], "log"),
        ([0, 1e-5, 1e-4, 1e-3, 1e-2], "symlog"),
        ([0, 0.001, 0.002, 0.003, 0.005, 0.007, 0.01, 0.015, 0.02, 0.03, 0.05], "symlog"),
        (list(np.linspace(0.05, np.pi - 0.05, 31)), "linear"),  # theta2: not log, though 0.05..3.09
        ([0.5, 0.75, 1, 1.25, 1.5, 2], "linear"),
        ([3, 10, 30, 1e4], "log"),
    ],
)
def test_an_axis_follows_its_grids_spacing(levels, expected):
    assert plots.spacing(levels) == expected


def test_a_line_never_joins_levels_more_than_30_times_apart():
    at, y = plots.broken(np.array([3.0, 10.0, 30.0, 1e4]), np.array([1.0, 2.0, 3.0, 4.0]))
    assert np.isnan(at[3]) and np.isnan(y[3]) and list(at[[0, 1, 2, 4]]) == [3, 10, 30, 1e4]


def test_every_input_column_has_a_unit():
    missing = [c for c in PARAMS if c not in plots.UNITS]
    assert missing == []
    assert plots.label("b") == "damping b [N s/m]" and plots.label("sigma0").endswith("(dimensionless)")
    assert set(COLUMNS) <= set(plots.UNITS)


SPEC = """
[sweep]
name = "plots"
samples = 4
method = "sobol"
seed = 5
supervisor = ["theorem", "dwell"]
controller = ["switching", "polar"]
t_end = 2.0

[params]
b = { dist = "loguniform", low = 20, high = 200 }
noise_x = { grid = [0.0, 1e-4, 1e-3] }
k_v = 2.0e4
delta_o = 10.0
delta_m = 0.005

[initial]
radius = { dist = "uniform", low = 0.5, high = 1.0 }
bearing = { dist = "uniform", low = "-pi", high = "pi" }
theta0 = 0.0

[plot]
heatmap = ["noise_x", "b"]
"""


@pytest.fixture(scope="module")
def data_dir(tmp_path_factory):
    root = tmp_path_factory.mktemp("plots")
    (root / "spec.toml").write_text(SPEC)
    assert cli.main(["sweep", str(root / "spec.toml"), "--out", str(root / "data"), "--no-progress"]) == 0
    return root / "data"


def test_a_heatmap_of_an_unswept_column_is_refused(data_dir, tmp_path, capsys):
    assert cli.main(["plot", str(data_dir), "--out", str(tmp_path), "--heatmap", "noise_x", "k_v"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("passwmr plot: error: --heatmap k_v: not a swept column of plots; the swept ones")
    assert "\n" not in err and not list(tmp_path.glob("*.png"))


def test_a_metric_is_not_applicable_where_no_robot_switched(data_dir):
    robots = load(data_dir).robots
    polar = robots["controller"] == "polar"
    assert robots.loc[polar, "premise_all"].all()  # vacuously true: the baseline never switches
    defined = plots._defined(robots, "premise_all")
    assert not defined[polar.to_numpy()].any() and defined[~polar.to_numpy()].any()


def test_plot_says_when_a_dataset_is_incomplete(data_dir, tmp_path, capsys):
    partial = tmp_path / "partial"
    partial.mkdir()
    (partial / "sweep.toml").write_text((data_dir / "sweep.toml").read_text())
    for folder in ("robots", "switches"):
        (partial / folder).mkdir()
    full = load(data_dir)
    # one chunk of the robots: rewrite the first half as a finished part
    from passwmr.sweep.dataset import Store

    half = len(full.robots) // 2
    robots = full.robots.iloc[:half]
    switches = full.switches[full.switches["robot"] < half]
    Store(partial).write(0, half, robots, switches, {})
    assert cli.main(["plot", str(partial), "--out", str(tmp_path / "figs")]) == 0
    err = capsys.readouterr().err
    assert f"is incomplete ({half} of {len(full.robots)} robots)" in err
