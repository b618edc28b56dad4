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


@pytest.fixture(scope="module", params=[1e-3, 8e-3], ids=["fine", "coarse"])
def swept(request, tmp_path_factory):
    root = tmp_path_factory.mktemp("dt")
    (root / "spec.toml").write_text(textwrap.dedent(SPEC.format(dt=request.param)))
    done = passwmr("sweep", str(root / "spec.toml"), "--out", str(root / "out"))
    assert done.returncode == 0, done.stderr
    return request.param, root / "out"


def test_the_sample_is_drawn_without_replacement_and_bounded():
    ids = check_dt.sample_ids(1000, 0.01, 200, seed=1)
    assert len(ids) == 200 == len(set(ids)) and ids.max() < 1000
    assert len(check_dt.sample_ids(50, 0.01, 200, seed=1)) == 50
    assert list(check_dt.sample_ids(10**6, 0.01, 200, seed=1)[:3]) == list(
        check_dt.sample_ids(10**6, 0.01, 200, seed=1)[:3]
    )


def test_check_dt_reports_per_arm_and_summarize_shows_it(swept):
    dt, out = swept
    done = passwmr("check-dt", str(out), "--minimum", "24")
    assert done.returncode == 0, done.stderr
    table = pd.read_parquet(out / check_dt.FILE)
    assert list(table.arm_name) == ["theorem", "dwell"] and table.robots.sum() == 24
    if dt == 1e-3:  # the default sweep's step: nothing it found depends on it
        assert (table.changed == 0).all() and (table.inaccurate == 0).all()
        assert (table.energy_drift_max < 1e-4).all()
    else:  # 8x coarser: the energy balance and the flags see it
        assert (table.inaccurate > 0).all() and (table.energy_drift_max > 1e-3).all()
    summary = passwmr("summarize", str(out))
    assert "dt check (passwmr check-dt):" in summary.stdout
    assert "robots rerun at dt/2" in summary.stdout
