"""Dask sweeps on this machine: throughput against the number of workers, and the client's cost per
chunk for each write mode (docs/dask.md, "Scaling").

    python benchmarks/dask_scaling.py throughput [--samples 32] [--chunk 64] [--repeat 2]
    python benchmarks/dask_scaling.py client [--chunks 16] [--robots 1024]

`throughput` runs sweeps/default.toml (fewer samples) locally on one thread, then on LocalClusters
of 1 and 2 single-threaded workers, then on a `dask scheduler` with `dask worker` processes, each
with --write-on client and workers (a directory here), and prints robots/s of each run, timed from
the call to its return (planning, every task and every commit included; the cluster started
before).

`client` measures what the client spends per chunk, without a cluster: one real chunk of the
spec is computed once, then for N chunks (the same tables under N ranges)
- client-side writing: unpickling the result as the scheduler hands it over, then Store.write;
- worker-side writing: Store.commit of a chunk a "worker" (this process, untimed) staged, to a
  directory and to an S3 API on 127.0.0.1 (moto's server), with the S3 requests per commit counted.
"""

from __future__ import annotations

import argparse
import os
import pickle
import shutil
import socket
import subprocess
import sys
import tempfile
import time
import uuid
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "python"))

from passwmr.sweep import dataset, parse, runner  # noqa: E402


def default_spec(samples: int):
    text = (ROOT / "sweeps" / "default.toml").read_text().replace("samples = 1024", f"samples = {samples}")
    return parse(text)


def throughput(args) -> None:
    import distributed

    from passwmr.sweep import distributed as on_dask

    spec = default_spec(args.samples)
    tmp = Path(tempfile.mkdtemp(prefix="passwmr-scaling-"))
    rows = []

    def timed(label, call):
        for i in range(args.repeat):
            out = tmp / f"{label.replace(' ', '_')}-{i}"
            t = time.perf_counter()
            call(out)
            seconds = time.perf_counter() - t
            rows.append((label, spec.n_robots / seconds))
            print(f"{label:45s} {spec.n_robots / seconds:8.1f} robots/s  ({seconds:.1f} s)", flush=True)
            shutil.rmtree(out)

    timed("local, threads=1", lambda out: runner.run(spec, out, chunk=args.chunk, threads=1, progress=False))
    for n in (1, 2):
        with distributed.LocalCluster(
            n_workers=n, threads_per_worker=1, processes=True, dashboard_address=":0"
        ) as cluster, distributed.Client(cluster) as client:  # fmt: skip
            client.run(lambda: __import__("passwmr.sweep.runner"))  # warm the workers
            for mode in ("client", "workers"):
                timed(f"LocalCluster {n} worker(s), write-on {mode}", lambda out, m=mode: on_dask.run(
                    spec, out, client, chunk=args.chunk, progress=False, write_on=m))  # fmt: skip
    with _processes(2) as address, distributed.Client(address) as client:
        client.wait_for_workers(2, timeout=120)
        client.run(lambda: __import__("passwmr.sweep.runner"))
        for mode in ("client", "workers"):
            timed(f"dask scheduler + 2 dask worker, write-on {mode}", lambda out, m=mode: on_dask.run(
                spec, out, client, chunk=args.chunk, progress=False, write_on=m))  # fmt: skip
    shutil.rmtree(tmp, ignore_errors=True)


class _processes:
    """`dask scheduler` and n `dask worker --nthreads 1` processes on 127.0.0.1, ended on exit."""

    def __init__(self, n: int):
        self.n, self.procs = n, []

    def __enter__(self) -> str:
        port = _free_port()
        env = {**os.environ, "PYTHONPATH": str(ROOT / "python")}
        self.procs.append(subprocess.Popen(
            ["dask", "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
            stderr=subprocess.DEVNULL, env=env,
        ))  # fmt: skip
        address = f"tcp://127.0.0.1:{port}"
        for _ in range(self.n):
            self.procs.append(subprocess.Popen(
                ["dask", "worker", address, "--nthreads", "1", "--no-dashboard"],
                stderr=subprocess.DEVNULL, env=env,
            ))  # fmt: skip
        time.sleep(2)
        return address

    def __exit__(self, *exc):
        for proc in reversed(self.procs):
            proc.kill()
            proc.wait()


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def client_cost(args) -> None:
    from passwmr.sweep import distributed as on_dask

    spec = default_spec(max(1, args.robots // 32 + 1))
    robots, switches = runner.simulate_chunk(spec, 0, args.robots, threads=None)
    print(f"one chunk of {args.robots} robots of sweeps/default.toml: {len(switches)} switch rows,"
          f" pickled {len(pickle.dumps((robots, switches))) / 1e6:.2f} MB", flush=True)  # fmt: skip
    run = {**runner.versions(), "seed": spec.seed, "started": "now"}
    meta = dataset.metadata(spec, run)
    n = args.chunks
    tmp = Path(tempfile.mkdtemp(prefix="passwmr-client-"))

    # client-side: what the client does per chunk, from the scheduler's bytes to the renamed part
    store = _store(tmp / "client", spec, run)
    blob = pickle.dumps((robots, switches))
    t, cpu = time.perf_counter(), time.process_time()
    for i in range(n):
        r, s = pickle.loads(blob)
        store.write(i * args.robots, (i + 1) * args.robots, r, s, meta)
    _line("client writes (unpickle + encode + write + fsync + rename)", t, cpu, n)

    # worker-side, a directory: the workers' staging is untimed, the client's commits timed
    store = _store(tmp / "shared", spec, run)
    t, cpu = time.perf_counter(), time.process_time()
    reports = _staged(store, robots, switches, meta, n, args.robots)
    _line("what a worker adds to its task (Store.stage: encode + write + fsync)", t, cpu, n)
    t, cpu = time.perf_counter(), time.process_time()
    for report in reports[: n // 2]:
        store.commit(report)
    _line("workers write, client commits one at a time (directory: md5 + 2 renames)", t, cpu, n // 2)
    t, cpu = time.perf_counter(), time.process_time()
    on_dask.commit_all(store, reports[n // 2 :])
    _line(f"  the same, {on_dask.COMMITTERS} commits at once (as a sweep does)", t, cpu, n - n // 2)

    with _moto(tmp / "moto.log") as log:
        store = _store("s3://scaling/run", spec, run)
        reports = _staged(store, robots, switches, meta, n, args.robots)
        before = log.stat().st_size
        t, cpu = time.perf_counter(), time.process_time()
        for report in reports[: n // 2]:
            store.commit(report)
        _line("workers write, client commits one at a time (S3 on 127.0.0.1, moto)", t, cpu, n // 2)
        t, cpu = time.perf_counter(), time.process_time()
        on_dask.commit_all(store, reports[n // 2 :])
        _line(f"  the same, {on_dask.COMMITTERS} commits at once (as a sweep does)", t, cpu, n - n // 2)
        time.sleep(0.5)  # the server's log flushed
        with open(log, "rb") as f:
            f.seek(before)
            lines = [line.split(b'"')[1].split()[0].decode() for line in f if line.count(b'"') >= 2]
        per = {m: lines.count(m) / n for m in sorted(set(lines))}
        print(f"    S3 requests per commit, by HTTP method (the server's log): {per}", flush=True)
    shutil.rmtree(tmp, ignore_errors=True)


def _store(root, spec, run):
    store = dataset.Store(root)
    store.initialize(spec, run)
    return store


def _staged(store, robots, switches, meta, n, size):
    return [store.stage(i * size, (i + 1) * size, robots, switches, meta, uuid.uuid4().hex) for i in range(n)]


def _line(what: str, t: float, cpu: float, n: int) -> None:
    wall, cpu = time.perf_counter() - t, time.process_time() - cpu
    print(f"{what:66s} {1e3 * wall / n:7.2f} ms wall, {1e3 * cpu / n:7.2f} ms client CPU per chunk"
          f" ({n} chunks)", flush=True)  # fmt: skip


class _moto:
    """moto's S3 server on 127.0.0.1 in a process of its own (not contending for this one's GIL),
    logging its requests to `log`, and a bucket."""

    def __init__(self, log: Path):
        self.log = log

    def __enter__(self) -> Path:
        port = _free_port()
        os.environ.update(
            AWS_ACCESS_KEY_ID="testing", AWS_SECRET_ACCESS_KEY="testing", AWS_DEFAULT_REGION="us-east-1",
            AWS_ENDPOINT_URL=f"http://127.0.0.1:{port}",
        )  # fmt: skip
        with open(self.log, "wb") as sink:
            self.server = subprocess.Popen(
                ["moto_server", "-H", "127.0.0.1", "-p", str(port)], stdout=sink, stderr=sink
            )
        import boto3

        deadline = time.monotonic() + 60
        while True:
            try:
                boto3.client("s3").create_bucket(Bucket="scaling")
                return self.log
            except Exception:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.2)

    def __exit__(self, *exc):
        self.server.kill()
        self.server.wait()


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="what", required=True)
    t = sub.add_parser("throughput")
    t.add_argument("--samples", type=int, default=32)
    t.add_argument("--chunk", type=int, default=64)
    t.add_argument("--repeat", type=int, default=2)
    c = sub.add_parser("client")
    c.add_argument("--chunks", type=int, default=16)
    c.add_argument("--robots", type=int, default=1024)
    args = p.parse_args()
    throughput(args) if args.what == "throughput" else client_cost(args)


if __name__ == "__main__":
    main()
