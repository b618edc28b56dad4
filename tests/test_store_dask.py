"""A sweep on Dask whose tasks are cancelled, or whose scheduler is killed: one clear line, the
finished parts stay, and a rerun (on Dask or locally) finishes the uninterrupted dataset."""

from __future__ import annotations

import signal
import socket
import subprocess
import sys
import time

import pytest
from test_store_resume import assert_same, spec_text

from passwmr import PasswmrError
from passwmr.sweep import load, parse, runner

distributed = pytest.importorskip("distributed")

from passwmr.sweep import distributed as on_dask  # noqa: E402  (after the skip)

SPEC = spec_text("lost", 96, seed=7, t_end=40.0, log_switches=4)
CHUNK = 8


@pytest.fixture
def scheduler():
    """A scheduler and one worker in processes of their own, so that the test can kill them."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    address = f"tcp://127.0.0.1:{port}"
    module = [sys.executable, "-m", "distributed.cli"]
    procs = [
        subprocess.Popen(
            [
                *module[:2],
                f"{module[2]}.dask_scheduler",
                "--host",
                "127.0.0.1",
                "--port",
                str(port),
                "--no-dashboard",
            ],
            stderr=subprocess.DEVNULL,
        ),
        subprocess.Popen(
            [*module[:2], f"{module[2]}.dask_worker", address, "--nthreads", "1", "--no-dashboard"],
            stderr=subprocess.DEVNULL,
        ),
    ]
    with distributed.Client(address, timeout=60) as client:
        client.wait_for_workers(1, timeout=60)
    yield address, procs[0]
    for proc in procs:
        proc.kill()
        proc.wait()


def _part_count(out) -> int:
    return len(list((out / "robots").glob("part-*.parquet"))) if (out / "robots").is_dir() else 0


def test_cancelled_tasks_then_a_killed_scheduler_stop_in_one_line_and_a_rerun_finishes(scheduler, tmp_path):
    import threading

    address, process = scheduler
    spec, out = parse(SPEC), tmp_path / "out"
    errors = []

    def sweep():
        try:
            on_dask.run(spec, out, address, chunk=CHUNK, progress=False, in_flight=2)
        except PasswmrError as exc:
            errors.append(exc)

    # another client cancels the sweep's tasks once two parts are written (again and again, so
    # that tasks submitted after a cancel are cancelled too)
    with distributed.Client(address, timeout=30) as other:
        thread = threading.Thread(target=sweep)
        thread.start()
        _until(lambda: _part_count(out) >= 2)
        while thread.is_alive():
            keys = [k for k in other.run_on_scheduler(lambda dask_scheduler: list(dask_scheduler.tasks))
                    if str(k).startswith("passwmr-chunk-")]  # fmt: skip
            other.cancel([distributed.Future(k, other) for k in keys], force=True)
            thread.join(0.05)
    assert not thread.is_alive() and len(errors) == 1
    message = str(errors[0])
    assert message.startswith("the Dask cluster stopped answering (robots ") and "was cancelled" in message
    assert f"finished chunks are kept in {out}: run the same command again" in message
    assert "\n" not in message
    kept = _part_count(out)
    assert 2 <= kept < spec.n_robots // CHUNK

    # the scheduler killed mid-run: the same kind of line, the parts written stay
    thread = threading.Thread(target=sweep)
    thread.start()
    _until(lambda: _part_count(out) >= kept + 1)
    process.send_signal(signal.SIGKILL)
    process.wait()
    thread.join(120)
    assert not thread.is_alive() and len(errors) == 2
    assert str(errors[1]).startswith("the Dask cluster stopped answering (") and "\n" not in str(errors[1])
    assert _part_count(out) > kept

    runner.run(spec, out, chunk=CHUNK, progress=False)  # a rerun here finishes what is left
    whole = tmp_path / "whole"
    runner.run(spec, whole, chunk=100, progress=False)
    assert_same(load(out), load(whole))


def _until(condition, timeout: float = 90) -> None:
    deadline = time.monotonic() + timeout
    while not condition():
        assert time.monotonic() < deadline, "timed out"
        time.sleep(0.01)
