"""`passwmr check-dt`: a sample of a sweep rerun at dt and dt/2, what changes said per arm."""

import subprocess
import sys
import textwrap

import pandas as pd
import pytest

from passwmr.sweep import check_dt

SPEC = """
[sweep]
name = "dtcheck"
samples = 16
replicates = 1
method = "random"
seed = 3
supervisor = ["theorem", "dwell"]
dt = {dt}
t_end = 3.0
log_switches = 8

[params]
m = 1.0
inertia = 1.0
d = 0.05
k_v = 2.0e4
delta_o = 10.0
delta_m = 0.005
k_w = 400.0
b_w = 40.0
theta1 = 0.0
b = {{ dist = "loguniform", low = 30, high = 300 }}
theta2 = {{ dist = "uniform", low = 0.6, high = "pi/2" }}
tau_d = 0.25

[initial]
radius = {{ dist = "uniform", low = 0.5, high = 1.5 }}
bearing = {{ dist = "uniform", low = "-pi", high = "pi" }}
theta0 = {{ dist = "uniform", low = "-pi", high = "pi" }}
"""


def passwmr(*args):
    return subprocess.run([sys.executable, "-m", "passwmr.cli", *args], capture_output=True, text=True)


def sweep_at(dt, spec, tmp_path_factory):
    """A sweep of `spec` at step dt, run by the CLI: (dt, its directory)."""
    root = tmp_path_factory.mktemp("dt")
    (root / "spec.toml").write_text(textwrap.dedent(spec.format(dt=dt)))
    done = passwmr("sweep", str(root / "spec.toml"), "--out", str(root / "out"))
    assert done.returncode == 0, done.stderr
    return dt, root / "out"


def checked(out, minimum: int) -> pd.DataFrame:
    """`passwmr check-dt` of a sweep directory: the table it wrote."""
    done = passwmr("check-dt", str(out), "--minimum", str(minimum))
    assert done.returncode == 0, done.stderr
    return pd.read_parquet(out / check_dt.FILE)


@pytest.fixture(scope="module", params=[1e-3, 8e-3], ids=["fine", "coarse"])
def swept(request, tmp_path_factory):
    return sweep_at(request.param, SPEC, tmp_path_factory)


def test_the_sample_is_drawn_without_replacement_and_bounded():
    ids = check_dt.sample_ids(1000, 0.01, 200, seed=1)
    assert len(ids) == 200 == len(set(ids)) and ids.max() < 1000
    assert len(check_dt.sample_ids(50, 0.01, 200, seed=1)) == 50
    assert list(check_dt.sample_ids(10**6, 0.01, 200, seed=1)[:3]) == list(
        check_dt.sample_ids(10**6, 0.01, 200, seed=1)[:3]
    )


def test_check_dt_reports_per_arm_and_summarize_shows_it(swept):
    dt, out = swept
    table = checked(out, 24)
    assert list(table.arm_name) == ["theorem", "dwell"] and table.robots.sum() == 24
    if dt == 1e-3:  # the default sweep's step: nothing it found depends on it
        assert (table.changed == 0).all() and (table.inaccurate == 0).all()
        assert (table.energy_drift_max < 1e-4).all()
    else:  # 8x coarser: the energy balance and the flags see it
        assert (table.inaccurate > 0).all() and (table.energy_drift_max > 1e-3).all()
    summary = passwmr("summarize", str(out))
    assert "dt check (passwmr check-dt):" in summary.stdout
    assert "robots rerun at dt/2" in summary.stdout


TEAM_SPEC = """
[sweep]
name = "dtcheck-teams"
samples = 8
replicates = 1
method = "random"
seed = 2
supervisor = "theorem"
dt = {dt}
t_end = 10.0
log_switches = 8

[team]
size = {{ grid = [2, 4] }}
spread = 1.0
graph = ["chain", "complete"]
t_end_power = 0.0

[params]
b = {{ dist = "loguniform", low = 1, high = 8 }}
k_v = {{ dist = "loguniform", low = 1, high = 8 }}
b_w = 3.0
k_w = 4.0
theta1 = 0.0
theta2 = "pi/2"
delta_o = 0.1
delta_m = 0.001

[robots]
theta0 = {{ dist = "uniform", low = "-pi", high = "pi" }}
"""


@pytest.fixture(scope="module", params=[4e-3, 0.2], ids=["fine", "coarse"])
def team_swept(request, tmp_path_factory):
    return sweep_at(request.param, TEAM_SPEC, tmp_path_factory)


def test_check_dt_reruns_teams_as_the_sweep_ran_them(team_swept):
    """The rerun at the sweep's own dt is the sweep's call: every stored column of the sampled
    teams comes back equal, so what the check compares at dt/2 is the dataset itself."""
    from passwmr.sweep import load

    _, out = team_swept
    data = load(out)
    ids = check_dt.sample_ids(data.spec.n_teams, 0.5, 8, seed=0)
    again = check_dt._team_runs(data, ids, data.spec.dt, threads=None)
    stored = data.teams.set_index("team").loc[ids].reset_index(drop=True)
    again = again.drop(columns="id")
    pd.testing.assert_frame_equal(again[stored.columns], stored, check_dtype=False)


def test_check_dt_of_a_team_sweep_reports_per_graph(team_swept):
    dt, out = team_swept
    table = checked(out, 16)
    assert list(table.arm_name) == ["chain", "complete"] and table.robots.sum() == 16
    if dt == 4e-3:  # the team-size study's step: nothing it found depends on it
        assert (table.changed == 0).all()
    else:  # 50x coarser: switch counts move in both graphs
        assert (table.n_switch_changed > 0).all()
    summary = passwmr("summarize", str(out))
    assert "teams rerun at dt/2" in summary.stdout and "energy drift" not in summary.stdout
