"""Team sweeps on Dask (Sec. V): the local run's dataset whether the client or the workers write, a
worker killed mid-sweep loses and duplicates nothing, and an interrupted sweep resumes."""
# ruff: noqa: F811  (`client`, the cluster fixture of test_sweep_dask, is a test argument here)

from __future__ import annotations

import subprocess
import sys

import pandas as pd
import pytest
from test_sweep_dask import KillOnce, client  # noqa: F401

from passwmr import PasswmrError
from passwmr.sweep import load, team

distributed = pytest.importorskip("distributed")

from passwmr.sweep import distributed as on_dask  # noqa: E402  (after the skip)

# two sizes and both graphs: chunks mix team sizes, run times and arms
TEAMS = """
[sweep]
name = "dask-teams"
samples = 6
replicates = 2
seed = 9
supervisor = ["theorem", "dwell"]
dt = 2e-3
t_end = 1.5
log_switches = 4
[team]
size = { grid = [2, 4] }
spread = 0.6
graph = ["chain", "complete"]
t_end_power = 1.0
[robots]
theta0 = { dist = "uniform", low = -1, high = 1 }
"""
CHUNK = 8
N_PARTS = -(-team.parse(TEAMS).n_teams // CHUNK)


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    out = tmp_path_factory.mktemp("teams") / "local"
    team.run(team.parse(TEAMS), out, chunk=CHUNK, progress=False)
    return load(out)


def assert_same_teams(got, expected):
    assert isinstance(got, type(expected)) and got.spec == expected.spec
    pd.testing.assert_frame_equal(got.teams, expected.teams, check_exact=True)
    pd.testing.assert_frame_equal(got.switches, expected.switches, check_exact=True)


def _parts(out) -> list[str]:
    return sorted(p.name for p in (out / "teams").glob("part-*.parquet"))


@pytest.mark.parametrize("write_on", ["client", "workers"])
def test_a_team_sweep_on_dask_makes_the_local_dataset(client, reference, tmp_path, write_on):
    out = tmp_path / "dask"
    on_dask.run(team.parse(TEAMS), out, client, chunk=CHUNK, progress=False, write_on=write_on)
    assert_same_teams(load(out), reference)
    assert _parts(out) == _parts(reference.root) and len(_parts(out)) == N_PARTS
    assert not (out / "robots").exists() and not (out / ".staged").exists()


@pytest.mark.parametrize("write_on", ["client", "workers"])
def test_a_worker_killed_mid_team_sweep_loses_and_duplicates_nothing(client, reference, tmp_path, write_on):
    marker = tmp_path / "killed"
    client.register_plugin(KillOnce(str(marker), nth=2), name="kill-once")
    try:
        out = tmp_path / "dask"
        on_dask.run(team.parse(TEAMS), out, client, chunk=CHUNK, progress=False, write_on=write_on)
    finally:
        client.unregister_worker_plugin("kill-once")
    assert marker.exists()
    client.wait_for_workers(2, timeout=120)
    assert_same_teams(load(out), reference)  # load refuses a team stored twice
    assert len(_parts(out)) == N_PARTS and not (out / ".staged").exists()


def test_an_interrupted_team_sweep_resumes_on_dask_or_locally(client, reference, tmp_path):
    def allowed_failures(dask_scheduler, n):
        old, dask_scheduler.allowed_failures = dask_scheduler.allowed_failures, n
        return old

    default = client.run_on_scheduler(allowed_failures, n=0)  # the first death of a task's worker is fatal
    client.register_plugin(KillOnce(str(tmp_path / "killed"), nth=2), name="kill-once")
    out = tmp_path / "dask"
    try:
        with pytest.raises(PasswmrError, match=r"^teams \d+\.\.\d+: workers kept dying while running"):
            on_dask.run(team.parse(TEAMS), out, client, chunk=CHUNK, progress=False, write_on="workers")
    finally:
        client.unregister_worker_plugin("kill-once")
        client.run_on_scheduler(allowed_failures, n=default)
    client.wait_for_workers(2, timeout=120)
    kept = _parts(out)
    assert len(kept) < N_PARTS
    stamps = {name: (out / "teams" / name).stat().st_mtime_ns for name in kept}
    spec_file = tmp_path / "teams.toml"
    spec_file.write_text(TEAMS)
    done = subprocess.run(  # the command line, against the same scheduler, finishes it
        [sys.executable, "-m", "passwmr.cli", "sweep", str(spec_file), "--out", str(out), "--chunk",
         str(CHUNK), "--dask", client.scheduler.address, "--no-progress"], capture_output=True, text=True,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert {name: (out / "teams" / name).stat().st_mtime_ns for name in kept} == stamps  # kept, not rerun
    assert_same_teams(load(out), reference)


def test_the_public_run_takes_a_team_spec_on_dask(client, reference, tmp_path):
    import passwmr

    got = passwmr.sweep.run(team.parse(TEAMS), tmp_path / "api", dask=client, chunk=CHUNK, progress=False)
    assert_same_teams(got, reference)
