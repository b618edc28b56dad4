"""One run at a time per sweep directory: a second run (local, Dask or team) is refused naming the
holder's pid and host, a stale lock of a dead process is taken over, and two concurrent sweeps
killed at seeded moments of their progress still end in the uninterrupted dataset."""

from __future__ import annotations

import random
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest
from test_store_resume import assert_same, spec_text, team_text

from passwmr.errors import SweepLockedError
from passwmr.sweep import dataset, load, parse, runner, team

SPEC = spec_text("lock", 384, seed=14, t_end=20.0, log_switches=4)  # long enough to be caught running
TEAM = team_text(2, 1.0, 64)


def test_a_second_run_is_refused_naming_the_holder(tmp_path):
    out = tmp_path / "out"
    runner.run(parse(SPEC.replace("samples = 384", "samples = 4")), out, progress=False)
    before = sorted(p.name for p in out.rglob("*"))
    with dataset.Lock(out):  # another run, as the kernel sees it (its own open file)
        holder = f"pid {__import__('os').getpid()} on host {socket.gethostname()}"
        with pytest.raises(SweepLockedError) as info:
            runner.run(parse(SPEC.replace("samples = 384", "samples = 4")), out, progress=False)
        assert str(info.value).startswith(f"{out}: another run is writing this sweep ({holder}, since ")
        assert "\n" not in str(info.value)
        distributed = pytest.importorskip("distributed")
        assert distributed  # the Dask path plans (and locks) before it starts any cluster
        from passwmr.sweep import distributed as on_dask

        with pytest.raises(SweepLockedError, match="another run is writing this sweep"):
            on_dask.run(parse(SPEC.replace("samples = 384", "samples = 4")), out, "local:1", progress=False)
    assert sorted(p.name for p in out.rglob("*")) == before  # nothing touched, the lock file gone


def test_a_team_sweep_is_locked_too(tmp_path):
    out = tmp_path / "teams"
    with dataset.Lock(out), pytest.raises(SweepLockedError, match="another run is writing this sweep"):
        team.run(team.parse(TEAM), out, progress=False)
    team.run(team.parse(TEAM), out, progress=False)
    assert load(out).complete and not (out / dataset.LOCK_FILE).exists()


def test_a_stale_lock_of_a_dead_process_is_taken_over(tmp_path):
    out = tmp_path / "out"
    small = parse(SPEC.replace("samples = 384", "samples = 4"))
    runner.run(small, out, chunk=4, progress=False)
    (out / dataset.LOCK_FILE).write_text("pid 4194304 on host gone, since 2020-01-01T00:00:00+00:00\n")
    runner.run(small, out, chunk=4, progress=False)  # no process holds it: taken, then released
    assert not (out / dataset.LOCK_FILE).exists() and load(out).complete


def test_two_concurrent_sweeps_killed_at_seeded_moments_give_the_uninterrupted_dataset(tmp_path):
    spec_file = tmp_path / "lock.toml"
    spec_file.write_text(SPEC)
    out = tmp_path / "out"
    command = [sys.executable, "-m", "passwmr.cli", "sweep", str(spec_file), "--out", str(out),
               "--chunk", "4", "--threads", "1", "--no-progress"]  # fmt: skip
    rng = random.Random(14)
    n_parts = parse(SPEC).n_robots // 4
    for _ in range(2):
        before = _parts(out)
        target = before + rng.randint(2, 8)  # when to kill, in parts written since this round began
        both = [subprocess.Popen(command, stderr=subprocess.PIPE, text=True) for _ in range(2)]
        refused = _wait(lambda both=both: next((p for p in both if p.poll() is not None), None), 90)
        stderr = refused.communicate()[1]
        assert refused.returncode == 2, stderr
        holder = next(p for p in both if p is not refused)
        assert f"another run is writing this sweep (pid {holder.pid} on host {socket.gethostname()}" in stderr
        _wait(lambda holder=holder, target=target: _parts(out) >= target or holder.poll() is not None, 90)
        assert holder.poll() is None, "the sweep finished before it could be killed; make SPEC larger"
        holder.send_signal(signal.SIGKILL)
        holder.communicate()
        assert before < _parts(out) < n_parts
    assert (out / dataset.LOCK_FILE).exists()  # left by the killed run: stale, taken over below
    subprocess.run(command, check=True, stderr=subprocess.DEVNULL)
    whole = tmp_path / "whole"
    runner.run(parse(SPEC), whole, chunk=100, progress=False)
    got, expected = load(out), load(whole)
    assert_same(got, expected)
    for path in (out / "damaged").rglob("*") if (out / "damaged").exists() else ():
        assert path.is_dir() or path.parent.name == "switches"  # only a kill's unpaired switches parts


def _parts(out: Path) -> int:
    return len(list((out / "robots").glob("part-*.parquet"))) if (out / "robots").is_dir() else 0


def _wait(condition, timeout: float):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = condition()
        if value:
            return value
        time.sleep(0.01)
    raise AssertionError("timed out")
