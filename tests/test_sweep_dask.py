"""A sweep on Dask: a LocalCluster of 2 processes makes the local run's dataset; a worker killed
mid-sweep has its tasks rerun, nothing lost or written twice; the client killed, a rerun resumes."""

from __future__ import annotations

import inspect
import io
import os
import random
import signal
import subprocess
import sys
import threading
import time

import pandas as pd
import pyarrow.parquet as pq
import pytest

from passwmr import InvalidInputError, PasswmrError, sweep
from passwmr.sweep import load, parse, runner

distributed = pytest.importorskip("distributed")

from passwmr.sweep import distributed as on_dask  # noqa: E402  (after the skip: imports nothing of dask)

SPEC = """
[sweep]
name = "dask"
samples = 32
replicates = 2
method = "sobol"
seed = 5
supervisor = ["theorem", "dwell"]
dt = 2e-3
t_end = 4.0
log_switches = 5

[params]
b = { dist = "loguniform", low = 1, high = 8 }
theta2 = { dist = "uniform", low = 0.8, high = "pi/2" }
tau_d = { grid = [0.25, 1.0] }

[initial]
radius = { dist = "uniform", low = 0.3, high = 1.5 }
bearing = { dist = "uniform", low = "-pi", high = "pi" }
theta0 = { dist = "uniform", low = "-pi", high = "pi" }
"""
CHUNK = 16


@pytest.fixture(scope="module")
def client():
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0"
    ) as cluster, distributed.Client(cluster) as client:  # fmt: skip
        yield client


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    out = tmp_path_factory.mktemp("dask") / "local"
    runner.run(parse(SPEC), out, chunk=CHUNK, progress=False)
    return load(out)


def assert_same_dataset(got, expected):
    pd.testing.assert_frame_equal(got.robots, expected.robots, check_exact=True)
    pd.testing.assert_frame_equal(got.switches, expected.switches, check_exact=True)
    assert got.spec == expected.spec and got.run["passwmr"] == expected.run["passwmr"]


def test_a_local_cluster_makes_the_local_dataset(client, reference, tmp_path):
    out, log = tmp_path / "dask", io.StringIO()
    on_dask.run(parse(SPEC), out, client.scheduler.address, chunk=CHUNK, stream=log)  # by address
    assert log.getvalue().splitlines()[-1].startswith(f"dask {reference.spec.n_robots} robots in ")
    data = load(out)
    assert_same_dataset(data, reference)
    for folder in ("robots", "switches"):  # the same files, the same schema and metadata
        names = sorted(p.name for p in (out / folder).glob("part-*.parquet"))
        assert names == sorted(p.name for p in (reference.root / folder).glob("part-*.parquet"))
        assert len(names) == -(-reference.spec.n_robots // CHUNK)
        for name in names:
            got = pq.read_schema(out / folder / name)
            expected = pq.read_schema(reference.root / folder / name)
            assert got.remove_metadata() == expected.remove_metadata()
            assert got.metadata[b"passwmr.spec"] == expected.metadata[b"passwmr.spec"]
    assert not list(out.rglob(".*.tmp"))


class KillOnce(distributed.WorkerPlugin):
    """Kills its worker (SIGKILL) as the `nth` chunk task it was given starts executing (or, with
    when="memory", as it finishes, before the scheduler hears of it), once in the whole cluster (the
    marker file decides), and leaves the killed pid and task key in the marker."""

    def __init__(self, marker: str, nth: int, when: str = "executing"):
        self.marker, self.nth, self.when = marker, nth, when

    def setup(self, worker):
        self.started = 0

    def transition(self, key, start, finish, **kwargs):
        if finish != self.when or not str(key).startswith(("passwmr-chunk-", "passwmr-write-")):
            return
        self.started += 1
        if self.started != self.nth:
            return
        try:
            fd = os.open(self.marker, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
        except FileExistsError:
            return
        os.write(fd, f"{os.getpid()} {key}".encode())
        os.close(fd)
        os.kill(os.getpid(), signal.SIGKILL)


def test_a_worker_killed_mid_sweep_has_its_tasks_rerun(client, reference, tmp_path):
    marker = tmp_path / "killed"
    pids = set(client.run(os.getpid).values())
    client.register_plugin(KillOnce(str(marker), nth=3), name="kill-once")
    try:
        out = tmp_path / "dask"
        on_dask.run(parse(SPEC), out, client, chunk=CHUNK, progress=False)
    finally:
        client.unregister_worker_plugin("kill-once")
    pid, key = marker.read_text().split()
    assert int(pid) in pids  # one of the cluster's workers died running `key`, ...
    client.wait_for_workers(2, timeout=120)
    assert int(pid) not in set(client.run(os.getpid).values())  # ... and its nanny replaced it
    a, b = (int(n) for n in key.rsplit("-", 2)[1:])
    assert (out / "robots" / f"part-{a:012d}-{b:012d}.parquet").exists()  # its chunk was run again
    data = load(out)  # load refuses a robot stored twice
    assert_same_dataset(data, reference)
    assert len(list((out / "robots").glob("part-*.parquet"))) == -(-reference.spec.n_robots // CHUNK)


def test_a_chunk_killing_its_workers_stops_the_sweep_and_a_rerun_finishes(client, reference, tmp_path):
    def allowed_failures(dask_scheduler, n):
        old, dask_scheduler.allowed_failures = dask_scheduler.allowed_failures, n
        return old

    default = client.run_on_scheduler(allowed_failures, n=0)  # the first death of a task's worker is fatal
    client.register_plugin(KillOnce(str(tmp_path / "killed"), nth=2), name="kill-once")
    out = tmp_path / "dask"
    try:
        with pytest.raises(PasswmrError, match=r"^robots \d+\.\.\d+: workers kept dying while running"):
            on_dask.run(parse(SPEC), out, client, chunk=CHUNK, progress=False)
    finally:
        client.unregister_worker_plugin("kill-once")
        client.run_on_scheduler(allowed_failures, n=default)
    client.wait_for_workers(2, timeout=120)
    assert len(list((out / "robots").glob("part-*.parquet"))) < -(-reference.spec.n_robots // CHUNK)
    on_dask.run(parse(SPEC), out, client, chunk=CHUNK, progress=False)  # the same call resumes
    assert_same_dataset(load(out), reference)


def test_a_worker_with_other_versions_is_refused():
    run = {**runner.versions(), "seed": 5}
    on_dask._check_versions(run, runner.versions(), "here")
    with pytest.raises(PasswmrError, match=r"a worker on node7 could change the numbers: numpy 1\.0 there, "):
        on_dask._check_versions(run, {**runner.versions(), "numpy": "1.0"}, "node7")


RESUME = SPEC.replace("samples = 32", "samples = 128").replace("t_end = 4.0", "t_end = 10.0")


def test_the_client_killed_then_rerun_resumes(tmp_path):
    spec_file = tmp_path / "resume.toml"
    spec_file.write_text(RESUME)
    out = tmp_path / "out"
    command = [sys.executable, "-m", "passwmr.cli", "sweep", str(spec_file), "--out", str(out)]
    command += ["--chunk", str(CHUNK), "--dask", "local:2"]
    n_parts = -(-parse(RESUME).n_robots // CHUNK)
    # its own session, so that workers it leaves behind can be ended by its process group
    proc = subprocess.Popen(command, stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        deadline = time.monotonic() + 60
        while len(list((out / "robots").glob("part-*.parquet"))) < 2 and time.monotonic() < deadline:
            time.sleep(0.01)
        time.sleep(random.uniform(0.0, 0.4))  # anywhere: computing, fetching, writing a part
        assert proc.poll() is None, "the sweep finished before it could be killed; make RESUME larger"
        proc.send_signal(signal.SIGKILL)  # the client: its LocalCluster's scheduler dies with it
        proc.wait()
    finally:
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    parts = sorted((out / "robots").glob("part-*.parquet"))
    assert 2 <= len(parts) < n_parts
    for part in parts:  # no partial file is ever visible
        pq.read_table(part)
    kept = {p.name: (p.stat().st_ino, p.stat().st_mtime_ns) for p in parts}

    subprocess.run(command, check=True, stderr=subprocess.DEVNULL, start_new_session=True)
    resumed = load(out)
    for name, stamp in kept.items():  # finished chunks were kept, not run again
        path = out / "robots" / name
        assert (path.stat().st_ino, path.stat().st_mtime_ns) == stamp
    assert len(list((out / "robots").glob("part-*.parquet"))) == n_parts
    assert not list(out.rglob(".*.tmp"))

    whole = tmp_path / "whole"
    runner.run(parse(RESUME), whole, chunk=100, progress=False)
    assert_same_dataset(resumed, load(whole))


def test_bad_cluster_arguments_and_a_missing_dask_are_named(tmp_path, monkeypatch):
    with pytest.raises(InvalidInputError, match=r"--dask local:0: local:N needs N >= 1"):
        on_dask.run(parse(SPEC), tmp_path / "a", "local:0", progress=False)
    with pytest.raises(InvalidInputError, match=r"--dask .*/none\.json: no such scheduler file"):
        on_dask.run(parse(SPEC), tmp_path / "a", str(tmp_path / "none.json"), progress=False)
    with pytest.raises(InvalidInputError, match=r"threads = 0: must be >= 1"):
        on_dask.run(parse(SPEC), tmp_path / "b", "local:1", threads=0, progress=False)
    with pytest.raises(InvalidInputError, match=r"in_flight = 0: must be >= 1"):
        on_dask.run(parse(SPEC), tmp_path / "b", "local:1", in_flight=0, progress=False)
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()  # refused before planning
    monkeypatch.setitem(sys.modules, "distributed", None)  # as if not installed
    with pytest.raises(ImportError, match=r"pip install 'passwmr\[dask\]'") as info:
        on_dask.run(parse(SPEC), tmp_path / "c", "local:2", progress=False)
    assert isinstance(info.value, on_dask.DaskMissingError)


def test_a_cluster_without_workers_stops_the_run_by_name_and_a_rerun_finishes(reference, tmp_path):
    """The scheduler keeps queued tasks while no worker is left; the run must not wait forever."""
    out = tmp_path / "out"
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=True, dashboard_address=":0"
    ) as cluster, distributed.Client(cluster) as client:  # fmt: skip

        def retire_when_a_part_is_written() -> None:
            deadline = time.monotonic() + 60
            while not list((out / "robots").glob("part-*.parquet")) and time.monotonic() < deadline:
                time.sleep(0.01)
            cluster.scale(0)

        retire = threading.Thread(target=retire_when_a_part_is_written, daemon=True)
        retire.start()
        started = time.monotonic()
        stranded = r"the Dask cluster has had no worker for 2 s; the \d+ finished chunks are kept in "
        with pytest.raises(PasswmrError, match=stranded) as info:
            sweep.run(spec_file(tmp_path), out, dask=client, chunk=CHUNK, progress=False, patience=2.0)
        assert str(info.value).endswith("start workers and run the same command again to finish")
        retire.join()
        assert time.monotonic() - started < 60  # a few seconds of patience, not forever
        kept = len(list((out / "robots").glob("part-*.parquet")))
        assert 1 <= kept < -(-parse(SPEC).n_robots // CHUNK)
        cluster.scale(1)
        client.wait_for_workers(1, timeout=60)
        resumed = sweep.run(spec_file(tmp_path), out, dask=client, chunk=CHUNK, progress=False)
    assert_same_dataset(resumed, reference)


def spec_file(tmp_path):
    path = tmp_path / "spec.toml"
    path.write_text(SPEC)
    return path


def test_patience_and_write_on_are_checked_before_anything_runs(tmp_path):
    with pytest.raises(InvalidInputError, match=r"patience = 0: must be > 0 seconds"):
        on_dask.run(parse(SPEC), tmp_path / "a", "local:1", patience=0, progress=False)
    with pytest.raises(InvalidInputError, match=r"write_on = 'workers': only with dask"):
        sweep.run(parse(SPEC), tmp_path / "a", write_on="workers", progress=False)
    assert inspect.signature(sweep.run).parameters["patience"].default == on_dask.PATIENCE
    command = [
        sys.executable,
        "-m",
        "passwmr.cli",
        "sweep",
        str(spec_file(tmp_path)),
        "--out",
        str(tmp_path / "a"),
    ]
    alone = subprocess.run([*command, "--patience", "5"], capture_output=True, text=True)
    assert alone.returncode == 2 and "--patience 5: only with --dask" in alone.stderr
    negative = subprocess.run(
        [*command, "--patience", "-1", "--dask", "local:1"], capture_output=True, text=True
    )
    assert (
        negative.returncode == 2
        and "--patience -1: must be >= 0 seconds (0 waits forever)" in negative.stderr
    )
    assert not (tmp_path / "a").exists()
