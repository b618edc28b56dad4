"""The package as a notebook user meets it: the top-level names, the command line's face, the Python
sweep API, the displays, the public plots, help() and the data dictionary."""

from __future__ import annotations

import inspect
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from matplotlib.figure import Figure

import passwmr
from passwmr import cli, dictionary, plot
from passwmr.errors import InvalidInputError
from passwmr.sweep.spec import tomllib
from passwmr.sweep.summarize import summarize

ROOT = Path(__file__).resolve().parents[1]
ENV = {**os.environ, "PYTHONPATH": str(Path(passwmr.__file__).parents[1])}  # the package under test

SPEC = {
    "sweep": {"name": "ux", "samples": 4, "replicates": 2, "method": "sobol", "seed": 2,
              "supervisor": ["theorem", "dwell"], "dt": 2e-3, "t_end": 4.0, "log_switches": 4},
    "params": {"b": {"dist": "loguniform", "low": 1, "high": 8}, "tau_d": {"grid": [0.0, 0.1]}},
    "initial": {"radius": {"dist": "uniform", "low": 0.3, "high": 1.5},
                "bearing": {"dist": "uniform", "low": "-pi", "high": "pi"}, "theta0": 0.0},
}  # fmt: skip


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    return passwmr.sweep.run(SPEC, tmp_path_factory.mktemp("ux") / "data", progress=False)


# --- import passwmr -------------------------------------------------------------------------------


def test_import_passwmr_reaches_the_presets_and_the_plots():
    code = (
        "import passwmr; p = passwmr.presets.get('fig4'); print(p.name, passwmr.rotating.__name__,"
        " passwmr.plot.__name__, 'matplotlib.pyplot' in __import__('sys').modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], env=ENV, capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["fig4", "passwmr.rotating", "passwmr.plot", "True"]
    light = "import passwmr, sys; print('matplotlib' in sys.modules, 'scipy' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", light], env=ENV, capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "False"]  # the submodules load on first touch only


def test_every_preset_runs():
    for name in passwmr.presets.names():
        assert callable(passwmr.presets.get(name).run), name
    team = passwmr.presets.get("fig6").run(t_end=2.0)
    twin = passwmr.presets.get("fig6").run(t_end=2.0, reference=True)
    assert isinstance(team, passwmr.TeamResult) and team.summary["status"].tolist() == ["ok"]
    np.testing.assert_allclose(team.robots[["x", "y", "theta"]], twin.robots[["x", "y", "theta"]], atol=1e-9)


# --- the command line -----------------------------------------------------------------------------


def test_version(capsys):
    with pytest.raises(SystemExit) as exit_:
        cli.main(["--version"])
    assert exit_.value.code == 0
    assert capsys.readouterr().out == f"passwmr {passwmr.__version__}\n"


def test_every_command_and_option_is_described():
    parser = cli.build_parser()
    commands = next(a for a in parser._actions if a.dest == "command").choices
    assert sorted(commands) == [
        "check-claims", "check-dt", "demo", "falsify", "figure", "plot", "summarize", "sweep",
    ]  # fmt: skip
    for name, sub in commands.items():
        assert sub.description and len(sub.description) > 60, name
        for action in sub._actions:
            assert action.help, f"{name} {action.dest}"


def test_a_closed_pipe_ends_quietly(data):
    read, write = os.pipe()
    os.close(read)  # the reader is gone before anything is written, as after `| head` has its lines
    try:
        done = subprocess.run(
            [sys.executable, "-m", "passwmr.cli", "summarize", str(data.root)],
            stdout=write, stderr=subprocess.PIPE, text=True, env=ENV, check=False,
        )  # fmt: skip
    finally:
        os.close(write)
    assert done.returncode == 0 and done.stderr == ""


# --- the sweep API --------------------------------------------------------------------------------


def test_run_takes_a_path_a_mapping_or_a_spec_and_returns_the_dataset(data, tmp_path):
    path = tmp_path / "ux.toml"
    path.write_text(data.spec.to_toml())
    spec = passwmr.sweep.Spec.from_file(path)
    assert spec == passwmr.sweep.parse_file(path)
    assert spec == passwmr.sweep.Spec.from_dict(tomllib.loads(path.read_text()), name="ux")
    for i, given in enumerate((path, str(path), spec)):
        again = passwmr.sweep.run(given, tmp_path / f"out{i}", progress=False, threads=1, chunk=5)
        assert type(again) is type(passwmr.load(tmp_path / f"out{i}"))
        pd.testing.assert_frame_equal(again.robots, data.robots, check_exact=True)
        pd.testing.assert_frame_equal(again.switches, data.switches, check_exact=True)


def test_run_shows_a_progress_bar(tmp_path, capsys):
    small = {**SPEC, "sweep": {**SPEC["sweep"], "samples": 2}}
    passwmr.sweep.run(small, tmp_path / "bar", chunk=4)
    err = capsys.readouterr().err
    assert "ux: 100%" in err and "16/16" in err and "robot/s" in err


def test_run_refuses_what_it_cannot_run(tmp_path):
    with pytest.raises(InvalidInputError, match="spec_or_path = int"):
        passwmr.sweep.run(3, tmp_path)
    with pytest.raises(InvalidInputError, match=r"sweep\.samples"):
        passwmr.sweep.Spec.from_dict({**SPEC, "sweep": {"samples": 0}})


def test_a_team_spec_runs_through_the_same_call(tmp_path):
    team = {
        "sweep": {"name": "tt", "samples": 2, "dt": 2e-3, "t_end": 2.0},
        "team": {"size": {"grid": [2, 3]}, "spread": 1.0},
        "params": {"k_v": 2.0, "delta_m": 0.002},
        "robots": {"theta0": 0.0},
    }
    got = passwmr.sweep.run(team, tmp_path / "tt", progress=False)
    assert isinstance(got, passwmr.sweep.TeamDataset) and got.complete
    assert got.teams["n"].tolist() == [2, 3, 2, 3]


# --- displays -------------------------------------------------------------------------------------


def test_a_result_shows_its_counts_and_claims():
    r = passwmr.presets.get("fig4").run()
    text = repr(r)
    assert "\n" not in text and len(text) < 300
    assert text.startswith("Result(1 robot; status ok 1; in L at t_end yes; n_switch 36;")
    card = r._repr_html_()
    assert "<table>" in card and "<td style='text-align:left'>36</td>" in card
    many = passwmr.simulate({"x0": [1.0, -1.0, 0.5, 2.0], "y0": 0.5, "theta0": 0.0, "b": 2.0}, t_end=5.0)
    entered = int(many.summary["t_enter"].notna().sum())
    assert f"in L at t_end {entered} of 4 ({entered / 4:.1%})" in repr(many)
    assert "trajectory: none" in repr(many)
    team = passwmr.presets.get("fig6").run(t_end=1.0)
    assert repr(team).startswith("TeamResult(1 team; status ok 1;") and "robots: 4 rows" in repr(team)
    assert "<table>" in team._repr_html_()


# --- plots ----------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def ensemble():
    rng = np.random.default_rng(4)
    n = 12
    robots = {"x0": rng.uniform(-1, 1, n), "y0": rng.uniform(-1, 1, n), "theta0": rng.uniform(-3, 3, n),
              "b": 2.0, "k_v": 4.0, "tau_d": 0.5}  # fmt: skip
    return passwmr.simulate(robots, dt=2e-3, t_end=3.0, supervisor="dwell", record_every=50)


def test_path_and_series_draw_any_robot(ensemble, tmp_path):
    for robot in (0, 7):
        fig = plot.path(ensemble, robot)
        assert isinstance(fig, Figure)
        path = fig.axes[0].collections[0]  # the path coloured by time
        mine = ensemble.trajectory[ensemble.trajectory["robot"] == robot]
        np.testing.assert_array_equal(path.get_segments()[0][0], mine[["x", "y"]].to_numpy()[0])
        fig = plot.series(ensemble, robot)
        assert fig.axes[0].get_ylabel() == r"$\theta$ [rad]"
        fig.savefig(tmp_path / f"s{robot}.png")
    with pytest.raises(InvalidInputError, match=r"robot = 12: the result has robots 0..11"):
        plot.path(ensemble, 12)
    bare = passwmr.simulate({"x0": 1.0, "y0": 0.0, "theta0": 0.0}, t_end=0.1)
    with pytest.raises(InvalidInputError, match="record_every"):
        plot.series(bare)
    team = passwmr.presets.get("fig6").run(t_end=2.0)
    assert isinstance(plot.path(team, 0), Figure) and isinstance(plot.series(team, 0), Figure)


def test_quantiles_are_the_quantiles_over_the_robots(ensemble):
    fig = plot.quantiles(ensemble, "phi")
    ax = fig.axes[0]
    traj = ensemble.trajectory
    grid = traj.pivot(index="t", columns="robot", values="phi").to_numpy()
    np.testing.assert_allclose(ax.lines[0].get_ydata(), np.median(grid, axis=1))
    outer = ax.collections[0].get_paths()[0].vertices[:, 1]  # the 5-95 % band's outline
    assert outer.max() == pytest.approx(np.quantile(grid, 0.95, axis=1).max())
    assert ax.get_yscale() == "log"
    rho = plot.quantiles(ensemble, "rho", q=(0.5,)).axes[0].lines[0].get_ydata()
    x, y = (traj.pivot(index="t", columns="robot", values=c) for c in ("x", "y"))
    grid = np.hypot(x, y)
    np.testing.assert_allclose(rho, np.median(grid, axis=1))
    with pytest.raises(InvalidInputError, match="column = 'nope'"):
        plot.quantiles(ensemble, "nope")


# --- help() ---------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "function", [passwmr.simulate, passwmr.simulate_team, passwmr.cm_bound, passwmr.load, passwmr.sweep.run]
)
def test_help_documents_every_argument(function):
    doc = inspect.getdoc(function)
    for name, parameter in inspect.signature(function).parameters.items():
        line = re.search(rf"^(\w+, )*{name}(, \w+)* : [^\n]*", doc, re.MULTILINE)
        assert line, f"{function.__name__}: {name} undocumented"
        if parameter.default not in (inspect.Parameter.empty, None):
            assert "default" in line[0], f"{function.__name__}: {name} without its default"
    if function is passwmr.simulate:
        for unit in (
            "dt : float, default 1e-3\n    RK4 step [s]",
            "t_end : float, default 30.0\n    Horizon [s]",
        ):
            assert unit in doc


# --- summaries ------------------------------------------------------------------------------------


def test_the_summary_keeps_censoring_and_saturation_apart_from_the_claims(data):
    text = summarize(data)
    robots = data.robots
    dt, steps = data.spec.dt, round(data.spec.t_end / data.spec.dt)
    for arm, name in enumerate(("theorem", "dwell")):
        block = text.split(f"arm {arm}: {name}")[1].split("\narm ")[0]
        claims, censored = block.split("Not yet in L at t_end (censored")
        assert "not in L at t_end" not in claims  # not among the claims' violations
        sub = robots[robots["arm"] == arm]
        line = re.search(r"\n      not in L at t_end\s+(\d+)", censored)
        assert int(line[1]) == int((~sub["entered"]).sum())
        n_d = np.maximum(np.floor(sub["tau_d"] / dt + 0.5), 1)
        saturated = (sub["n_switch"] >= 0.9 * np.floor(steps / n_d)).sum()
        assert int(re.search(r"n_switch saturated\s+(\d+)", censored)[1]) == saturated
        short = re.search(r"dwell with tau_d below one step\s+(\d+)", censored)
        if name == "dwell":
            assert saturated > 0 and int(short[1]) == int((sub["tau_d"] < dt).sum()) > 0
        else:
            assert short is None  # the theorem's conditions, not the dwell, limit its switching


# --- the data dictionary --------------------------------------------------------------------------


def test_the_data_dictionary_is_generated_and_matches_real_tables(data, tmp_path):
    assert (ROOT / "docs" / "columns.md").read_text() == dictionary.markdown()
    tables = dictionary.tables()
    assert tuple(data.robots.columns) == tables["Dataset.robots"]
    assert tuple(data.switches.columns) == tables["Dataset.switches"]
    r = passwmr.simulate({"x0": 1.0, "y0": 0.0, "theta0": 0.0}, t_end=0.1, record_every=10)
    for name in ("summary", "switches", "trajectory"):
        assert tuple(getattr(r, name).columns) == tables[f"Result.{name}"]
    team = passwmr.presets.get("fig6").run(t_end=0.1, record_every=10)
    for name in ("summary", "robots", "switches", "trajectory", "team_trajectory"):
        assert tuple(getattr(team, name).columns) == tables[f"TeamResult.{name}"]
    team = {
        "sweep": {"samples": 1, "t_end": 0.5},
        "team": {"size": 2, "spread": 1.0},
        "robots": {"theta0": 0.0},
    }
    teams = passwmr.sweep.run(team,
                              tmp_path / "t", progress=False)  # fmt: skip
    assert tuple(teams.teams.columns) == tables["TeamDataset.teams"]
    assert tuple(teams.switches.columns) == tables["TeamDataset.switches"]
    for columns in tables.values():
        for c in columns:
            assert dictionary.DESCRIPTIONS[c][1], c
