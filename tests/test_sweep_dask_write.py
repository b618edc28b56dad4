"""Workers write their own chunks (--write-on workers) to an S3 API served on 127.0.0.1 (moto) and to
a shared directory: the dataset is the local run's, and nothing is lost or duplicated when a worker
dies mid-chunk or between writing and reporting, or the client dies mid-sweep and is rerun."""
# ruff: noqa: F811  (`scheduler`, the fixture of test_store_dask, is a test argument here)

from __future__ import annotations

import os
import random
import signal
import socket
import subprocess
import sys
import time

import pyarrow.parquet as pq
import pytest
from test_store_dask import scheduler  # noqa: F401  (a scheduler and a worker in processes of their own)
from test_sweep_dask import CHUNK, RESUME, SPEC, KillOnce, assert_same_dataset

from passwmr import InvalidInputError
from passwmr.errors import DamagedFileError, SweepLockedError
from passwmr.sweep import dataset, load, parse, runner, storage

distributed = pytest.importorskip("distributed")
moto_server = pytest.importorskip("moto.server")
pytest.importorskip("s3fs")

from passwmr.sweep import distributed as on_dask  # noqa: E402  (after the skip)

BUCKET = "sweeps"
N_PARTS = -(-parse(SPEC).n_robots // CHUNK)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def s3():
    """An S3 API on 127.0.0.1 (moto's server, in a thread of this process), reached by this process
    and by every worker process started after it through the AWS_* variables; yields the bucket's
    boto3 client."""
    import boto3

    port = _free_port()
    server = moto_server.ThreadedMotoServer(ip_address="127.0.0.1", port=port, verbose=False)
    server.start()
    with pytest.MonkeyPatch.context() as env:
        env.setenv("AWS_ACCESS_KEY_ID", "testing")
        env.setenv("AWS_SECRET_ACCESS_KEY", "testing")
        env.setenv("AWS_DEFAULT_REGION", "us-east-1")
        env.setenv("AWS_ENDPOINT_URL", f"http://127.0.0.1:{port}")
        env.setenv("PASSWMR_LOCK_LEASE", "2")  # a killed client's lock is taken over 2 s later
        client = boto3.client("s3")
        client.create_bucket(Bucket=BUCKET)
        yield client
    server.stop()


def _cluster():
    return distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0")


@pytest.fixture(scope="module")
def cluster(s3):
    with _cluster() as local, distributed.Client(local) as client:
        yield client


@pytest.fixture
def own_cluster(s3):
    """A cluster for one test that kills a worker: the shared one is left as it was."""
    with _cluster() as local, distributed.Client(local) as client:
        yield client


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    out = tmp_path_factory.mktemp("write") / "local"
    runner.run(parse(SPEC), out, chunk=CHUNK, progress=False)
    return load(out)


def _keys(s3, prefix: str) -> list[str]:
    pages = s3.get_paginator("list_objects_v2").paginate(Bucket=BUCKET, Prefix=f"{prefix}/")
    return sorted(o["Key"][len(prefix) + 1 :] for page in pages for o in page.get("Contents", ()))


def _assert_only_committed(names: list[str], n_parts: int, folder: str = "robots") -> None:
    """Exactly the committed layout: sweep.toml and one part per chunk in each folder, no attempt
    left in .staged/, no lock."""
    assert sum(n.startswith(f"{folder}/part-") for n in names) == n_parts
    assert sum(n.startswith("switches/part-") for n in names) == n_parts
    assert names.count("sweep.toml") == 1 and len(names) == 2 * n_parts + 1, names


def _local_names(root) -> list[str]:
    return sorted(str(p.relative_to(root)) for p in root.rglob("*") if p.is_file())


@pytest.mark.parametrize("write_on", ["workers", "client"])
def test_workers_or_the_client_write_to_s3_the_local_dataset(s3, cluster, reference, write_on):
    url = f"s3://{BUCKET}/both-{write_on}"
    on_dask.run(parse(SPEC), url, cluster, chunk=CHUNK, progress=False, write_on=write_on)
    assert_same_dataset(load(url), reference)
    _assert_only_committed(_keys(s3, f"both-{write_on}"), N_PARTS)
    for name in ("robots", "switches"):  # the same bytes' schema and metadata as the local parts
        fs, path = storage.location(url).fs, f"{BUCKET}/both-{write_on}/{name}/{dataset.part_name(0, CHUNK)}"
        with fs.open(path, "rb") as f:
            got = pq.read_schema(f)
        expected = pq.read_schema(reference.root / name / dataset.part_name(0, CHUNK))
        assert got.remove_metadata() == expected.remove_metadata()
        started = b"passwmr.run"  # holds the run's start time: the rest of the metadata is the same
        assert {k: v for k, v in got.metadata.items() if k != started} == {
            k: v for k, v in expected.metadata.items() if k != started
        }


@pytest.mark.parametrize("write_on", ["workers", "client"])
def test_workers_or_the_client_write_to_a_shared_directory_the_local_dataset(
    cluster, reference, tmp_path, write_on
):
    out = tmp_path / "shared"
    on_dask.run(parse(SPEC), f"file://{out}", cluster, chunk=CHUNK, progress=False, write_on=write_on)
    assert_same_dataset(load(out), reference)
    _assert_only_committed(_local_names(out), N_PARTS)


@pytest.mark.parametrize("where", ["s3", "shared"])
@pytest.mark.parametrize("when", ["executing", "memory"])
def test_a_worker_killed_mid_chunk_or_before_its_report_loses_and_duplicates_nothing(
    s3, own_cluster, reference, tmp_path, where, when
):
    cluster = own_cluster
    """when = executing: killed as its chunk starts; memory: killed with its attempt written but
    not reported, so that attempt is never committed and the rerun's is."""
    marker = tmp_path / "killed"
    out = f"s3://{BUCKET}/kill-{when}" if where == "s3" else str(tmp_path / "shared")
    cluster.register_plugin(KillOnce(str(marker), nth=2, when=when), name="kill-once")
    try:
        on_dask.run(parse(SPEC), out, cluster, chunk=CHUNK, progress=False, write_on="workers")
    finally:
        cluster.unregister_worker_plugin("kill-once")
    assert marker.exists()  # a worker did die
    cluster.wait_for_workers(2, timeout=120)
    assert_same_dataset(load(out), reference)  # load refuses a robot stored twice
    names = _keys(s3, f"kill-{when}") if where == "s3" else _local_names(tmp_path / "shared")
    _assert_only_committed(names, N_PARTS)


def test_commit_refuses_an_attempt_whose_bytes_differ_from_its_report(s3, reference):
    store = dataset.Store(f"s3://{BUCKET}/tampered")
    store.initialize(reference.spec, reference.run)
    robots, switches = runner.simulate_chunk(reference.spec, 0, CHUNK)
    meta = dataset.metadata(reference.spec, reference.run)
    report = store.stage(0, CHUNK, robots, switches, meta, "attempt1")
    staged = store.root / dataset.STAGED / "attempt1" / "robots" / dataset.part_name(0, CHUNK)
    original = staged.read_bytes()
    storage.put(staged, original[:-1] + b"\0")  # the store changed a byte
    with pytest.raises(DamagedFileError, match=r"robots/part-0+-0+16\.parquet: holds md5 [0-9a-f]{32}, "):
        store.commit(report)
    assert store.finished() == []  # nothing committed
    storage.put(staged, original)
    store.commit(report)
    assert store.finished() == [(0, CHUNK)]
    assert not (store.root / dataset.STAGED / "attempt1").exists()


def test_commits_run_several_at_once_and_stop_at_the_first_failure_with_none_left_running():
    committed, at_once, running = [], [], set()

    class Store:
        def commit(self, report):
            running.add(report["start"])
            at_once.append(len(running))
            time.sleep(0.02)
            running.discard(report["start"])
            if report["start"] == 6:
                raise DamagedFileError("chunk 6: bad")
            committed.append(report["start"])

    done = []
    on_dask.commit_all(Store(), ({"start": i} for i in range(6)), done.append, threads=3)
    assert sorted(committed) == list(range(6)) and sorted(r["start"] for r in done) == sorted(committed)
    assert max(at_once) == 3  # the waits overlap, up to `threads`
    committed.clear()
    with pytest.raises(DamagedFileError, match="chunk 6: bad"):
        on_dask.commit_all(Store(), ({"start": i} for i in range(100)), threads=3)
    after = len(committed)
    time.sleep(0.1)
    assert len(committed) == after < 20 and not running  # nothing commits once it has raised


def test_the_lock_on_s3_refuses_a_second_run_and_is_taken_over_once_its_holder_stops_renewing(s3):
    root = storage.location(f"s3://{BUCKET}/locked")
    first = storage.Lease(root, lease=2.0).acquire()
    try:
        time.sleep(1.5)  # renewed meanwhile (every lease/3 s): still held
        with pytest.raises(SweepLockedError, match=r"another run is writing this sweep \(pid \d+ on host "):
            storage.Lease(root, lease=2.0).acquire()
    finally:
        first._stop.set()  # the holder dies: it stops renewing, and never releases
        first._thread.join()
    time.sleep(2.5)
    second = storage.Lease(root, lease=2.0).acquire()  # taken over
    try:
        with pytest.raises(OSError):  # the dead holder's renewal would now fail: its ETag is gone
            root.fs.pipe_file(first.path.path, b"x", IfMatch=first.etag)
    finally:
        second.release()
    assert not first.path.exists()


def test_a_bucket_that_does_not_exist_is_named_in_one_line(s3):
    with pytest.raises(InvalidInputError, match=r"^s3://no-such-bucket/run: cannot write there \(") as info:
        runner.run(parse(SPEC), "s3://no-such-bucket/run", chunk=CHUNK, progress=False)
    assert "\n" not in str(info.value)


def test_write_on_is_checked(tmp_path):
    with pytest.raises(InvalidInputError, match=r"^--write-on disk: expected client or workers$"):
        on_dask.run(parse(SPEC), tmp_path / "a", "local:1", write_on="disk", progress=False)
    assert on_dask.default_write_on("s3://b/run") == "workers"
    assert on_dask.default_write_on(tmp_path) == on_dask.default_write_on(f"file://{tmp_path}") == "client"
    spec_file = tmp_path / "s.toml"
    spec_file.write_text(SPEC)
    done = subprocess.run(
        [sys.executable, "-m", "passwmr.cli", "sweep", str(spec_file), "--out", str(tmp_path / "b"),
         "--write-on", "workers"], capture_output=True, text=True,
    )  # fmt: skip
    assert done.returncode == 2 and "--write-on workers: only with --dask" in done.stderr
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()


@pytest.mark.parametrize("where", ["s3", "shared"])
def test_the_client_killed_mid_sweep_then_rerun_resumes_to_the_local_dataset(s3, tmp_path, where):
    spec_file = tmp_path / "resume.toml"
    spec_file.write_text(RESUME)
    out = f"s3://{BUCKET}/resume" if where == "s3" else f"file://{tmp_path / 'shared'}"
    command = [sys.executable, "-m", "passwmr.cli", "sweep", str(spec_file), "--out", out, "--no-progress",
               "--chunk", str(CHUNK), "--dask", "local:2", "--write-on", "workers"]  # fmt: skip
    n_parts = -(-parse(RESUME).n_robots // CHUNK)
    store = dataset.Store(out)
    proc = subprocess.Popen(command, stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        deadline = time.monotonic() + 90
        while len(store.finished()) < 2 and time.monotonic() < deadline:
            time.sleep(0.05)
        time.sleep(random.uniform(0.0, 0.4))  # anywhere: computing, staging, committing
        assert proc.poll() is None, "the sweep finished before it could be killed; make RESUME larger"
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    finally:
        try:
            os.killpg(proc.pid, signal.SIGKILL)  # its LocalCluster's workers too
        except ProcessLookupError:
            pass
    kept = store.finished()
    assert 2 <= len(kept) < n_parts
    assert load(out).robots["robot"].nunique() == sum(b - a for a, b in kept)  # committed parts read
    time.sleep(2.5)  # on S3 the dead client's lease runs out (PASSWMR_LOCK_LEASE = 2)
    subprocess.run(command, check=True, stderr=subprocess.DEVNULL, start_new_session=True)
    whole = tmp_path / "whole"
    runner.run(parse(RESUME), whole, chunk=100, progress=False)
    assert_same_dataset(load(out), load(whole))
    names = _keys(s3, "resume") if where == "s3" else _local_names(tmp_path / "shared")
    names = [n for n in names if not n.startswith("damaged/")]  # a kill between the two moves
    _assert_only_committed(names, n_parts)


def test_the_client_killed_while_its_scheduler_lives_then_rerun_against_it(scheduler, tmp_path):
    """The scheduler may still run the dead client's tasks when the rerun plans (and cleans the
    staging): the rerun's writing tasks are its own, so it never commits an attempt it removed."""
    address, _ = scheduler
    spec_file = tmp_path / "resume.toml"
    spec_file.write_text(RESUME)
    out = tmp_path / "shared"
    command = [sys.executable, "-m", "passwmr.cli", "sweep", str(spec_file), "--out", str(out),
               "--no-progress", "--chunk", str(CHUNK), "--dask", address,
               "--write-on", "workers"]  # fmt: skip
    proc = subprocess.Popen(command, stderr=subprocess.DEVNULL)
    store = dataset.Store(out)
    deadline = time.monotonic() + 90
    while len(store.finished()) < 2 and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.05)
    assert proc.poll() is None, "the sweep finished before it could be killed; make RESUME larger"
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    done = subprocess.run(command, capture_output=True, text=True)  # at once, the scheduler still busy
    assert done.returncode == 0, done.stderr
    whole = tmp_path / "whole"
    runner.run(parse(RESUME), whole, chunk=100, progress=False)
    assert_same_dataset(load(out), load(whole))
    names = [n for n in _local_names(out) if not n.startswith("damaged/")]
    _assert_only_committed(names, -(-parse(RESUME).n_robots // CHUNK))
