"""Run the chunks of a sweep as Dask tasks, for sweeps that outgrow one machine (docs/dask.md).

    run(spec, out, "local:4")            a LocalCluster of 4 worker processes on this machine
    run(spec, out, "tcp://host:8786")    a running scheduler (or a scheduler file, *.json)
    run(spec, out, client)               a distributed.Client you made

Where the parts are written is `write_on`:

- "client" (the default for a local directory): workers compute chunks (`engine.simulate_chunk`
  of the spec's kind, robots or teams) and return the two tables; this process writes them with
  the same `engine.plan` and `Store.write` as a local run. A worker killed mid-sweep loses only
  results it had not handed back; the scheduler reruns its tasks elsewhere, and since only the
  client writes, each part is written once, atomically.
- "workers" (the default for a URL, e.g. s3://bucket/run; or a directory every worker sees):
  each task also writes its chunk, as one attempt under DIR/.staged/TOKEN/ (`Store.stage`, a fresh
  token per attempt), and returns only the report (range, rows, md5 of each file). The client
  commits a chunk from its report (`Store.commit`: digests checked, files moved to their final
  names). Two attempts of one chunk (a worker that died after writing) never collide, and only a
  reported attempt is committed; the rest of .staged/ is removed at the end and by any rerun.

Either way the dataset has a local run's layout and content, and with the client killed, the
committed parts are kept and a rerun plans only the rest, as a local run does.

Task keys are a function of the spec and the chunk ("passwmr-chunk-<spec hash>-<start>-<stop>"),
so the dashboard names what runs, and two clients asking for one chunk at once share one task
(a writing task's key also carries a token of its run: its attempt is that run's to commit).

With the client writing, the results funnel through it (no shared filesystem needed, but its
bandwidth bounds the output rate); a bounded number of chunks is in flight, so its memory stays
bounded too. Where each mode stops scaling is measured in docs/dask.md. dask and distributed
(and fsspec, s3fs for URLs) are an optional extra, `pip install "passwmr[dask]"`.
"""

from __future__ import annotations

import functools
import hashlib
import socket
import sys
import time
import uuid
from collections.abc import Iterator
from contextlib import closing, contextmanager
from pathlib import Path

from ..errors import InvalidInputError, PasswmrError
from . import engine, runner, sampling
from .dataset import Store
from .progress import Progress
from .spec import Spec
from .storage import Url, location

LOCAL = "local:"
WRITE_ON = ("client", "workers")
_REFRESH = 1.0  # seconds between looks at the cluster's size, which may grow or shrink
PATIENCE = 300.0  # seconds without a worker before a run gives up (the scheduler would wait forever)


class DaskMissingError(PasswmrError, ImportError):
    """dask.distributed is not installed."""


def run(
    spec,
    out,
    cluster,
    *,
    chunk: int | None = None,
    threads: int | None = 1,
    in_flight: int | None = None,
    progress: bool | None = True,
    stream=None,
    write_on: str | None = None,
    patience: float | None = PATIENCE,
) -> Store:
    """Run (or finish) `spec` (of robots, or of teams: team.TeamSpec) into `out` (a directory or an
    fsspec URL) on a Dask cluster; returns the finished Store.

    `chunk` is items per task (default 1024 robots, 64 teams). `cluster` is "local:N", a
    scheduler address or scheduler file, or a `distributed.Client`.
    `threads` is the core's thread count inside each task: 1 (the default) fits one task per
    worker thread. `in_flight` bounds the chunks submitted and not yet committed (default: twice
    the cluster's threads, at least 4), which bounds the results held in memory. `write_on` is
    "client" or "workers" (module docstring); the default is "workers" for a URL, else "client".
    `patience` is how long (seconds) the cluster may have no worker before the run stops with a
    named error, keeping what is committed (None: wait for workers forever, e.g. an adaptive
    cluster whose jobs queue for hours).
    """
    _target(cluster)  # a wrong argument is named before anything runs
    if threads is not None and threads < 1:
        raise InvalidInputError(f"threads = {threads}: must be >= 1")
    if in_flight is not None and in_flight < 1:
        raise InvalidInputError(f"in_flight = {in_flight}: must be >= 1")
    if patience is not None and not patience > 0:
        raise InvalidInputError(f"patience = {patience}: must be > 0 seconds (or None: wait forever)")
    write_on = default_write_on(out) if write_on is None else write_on
    if write_on not in WRITE_ON:
        raise InvalidInputError(f"--write-on {write_on}: expected {' or '.join(WRITE_ON)}")
    kind = kind_of(spec)
    with engine.plan(kind, spec, out, chunk=chunk) as ready:  # validated and locked before any cluster starts
        if not ready.todo:
            return _write_all(ready, iter(()), progress, stream)
        try:
            with connect(cluster) as client:
                task, args = (stage_chunk, (_shared(ready.store.root), ready.meta))
                if write_on == "client":
                    task, args = compute_chunk, ()
                pace = (threads, in_flight, patience)
                with closing(_results(client, kind, ready, pace, task, args)) as results:
                    return _write_all(ready, results, progress, stream)
        except PasswmrError:
            raise
        except Exception as exc:  # the scheduler lost, the futures cancelled, the connection closed
            if not _lost(exc):
                raise
            done = len(ready.store.finished())
            if isinstance(exc, _Stranded):
                raise PasswmrError(
                    f"{exc}; the {done} finished chunks are kept in {ready.store.root}: start workers"
                    " and run the same command again to finish"
                ) from None
            why = _one_line(exc) if isinstance(exc, _Lost) else f"{type(exc).__name__}: {_one_line(exc)}"
            raise PasswmrError(
                f"the Dask cluster stopped answering ({why}); the"
                f" {done} finished chunks are kept in {ready.store.root}: run the same command again"
                " (against a running scheduler) to finish"
            ) from None


@contextmanager
def connect(cluster) -> Iterator:
    """A Client for "local:N" (closing the cluster after), an address or scheduler file, or a Client."""
    distributed = _distributed()
    kind, where = _target(cluster)
    if kind == "client":
        yield where
        return
    if kind == "local":
        # one thread per worker, one core-thread per task (threads=1): no oversubscription
        with distributed.LocalCluster(n_workers=where, threads_per_worker=1, processes=True) as local:
            with distributed.Client(local) as client:
                _announce(client)
                yield client
        return
    try:
        client = distributed.Client(scheduler_file=where) if kind == "file" else distributed.Client(where)
    except (OSError, ValueError) as exc:  # a timeout is an OSError; a malformed address a ValueError
        raise PasswmrError(f"--dask {where}: cannot connect to the scheduler: {exc}") from None
    with client:
        _announce(client)
        yield client


def _target(cluster) -> tuple:
    """("client", Client), ("local", N), ("file", path) or ("address", address)."""
    distributed = _distributed()
    if isinstance(cluster, distributed.Client):
        return "client", cluster
    where = str(cluster)
    if where.startswith(LOCAL):
        n = where[len(LOCAL) :]
        if not n.isdigit() or int(n) < 1:
            raise InvalidInputError(f"--dask {where}: local:N needs N >= 1 worker processes")
        return "local", int(n)
    if where.endswith(".json"):
        if not Path(where).is_file():  # Client(scheduler_file=) would wait for it forever
            raise InvalidInputError(f"--dask {where}: no such scheduler file")
        return "file", where
    return "address", where


def spec_key(spec: Spec) -> str:
    """A short hash of the canonical spec: with the chunk bounds, the key of a chunk's task."""
    return hashlib.sha256(spec.to_toml().encode()).hexdigest()[:16]


def default_write_on(out) -> str:
    """Workers write to a URL (the point of one); the client to a local directory (no shared
    filesystem needed)."""
    return "workers" if isinstance(location(out), Url) else "client"


def kind_of(spec) -> engine.Kind:
    """The engine's kind of a spec: teams for a team spec, else robots."""
    from .team import TEAMS
    from .team_spec import TeamSpec

    return TEAMS if isinstance(spec, TeamSpec) else runner.ROBOTS


def _kind(noun: str) -> engine.Kind:
    """A kind by its noun, the name a task carries ("robots", "teams")."""
    from .team import TEAMS

    return TEAMS if noun == TEAMS.noun else runner.ROBOTS


def compute_chunk(noun: str, text: str, start: int, stop: int, threads: int | None):
    """The task when the client writes: the tables of items start..stop-1 of the spec of kind `noun`
    in canonical TOML `text`, and what the client checks of the worker (its versions, its host)."""
    spec, design = _design(noun, text)
    tables = engine.simulate_chunk(_kind(noun), spec, start, stop, design, threads=threads)
    return tables, engine.versions(), socket.gethostname()


def stage_chunk(noun: str, text: str, start: int, stop: int, threads: int | None, out: str, meta: dict):
    """The task when workers write: compute the chunk, write it as a fresh attempt under
    `out`/.staged/ and return its report (Store.stage), with the worker's versions and host."""
    kind = _kind(noun)
    spec, design = _design(noun, text)
    items, switches = engine.simulate_chunk(kind, spec, start, stop, design, threads=threads)
    host = socket.gethostname()
    try:
        report = kind.parts(out).stage(start, stop, items, switches, meta, uuid.uuid4().hex)
    except OSError as exc:  # no credentials, no such bucket, the shared directory not mounted here
        raise PasswmrError(
            f"a worker on {host} cannot write {out} ({type(exc).__name__}: {_one_line(exc)}); give every"
            " worker access to it, or use --write-on client"
        ) from None
    return report, engine.versions(), host


@functools.lru_cache(maxsize=4)
def _design(noun: str, text: str) -> tuple[Spec, sampling.Design]:
    # one Design per spec and worker process: the "lhs" method builds its whole hypercube once
    spec = _kind(noun).parse(text)
    return spec, _kind(noun).design(spec)


def _write_all(ready: engine.Plan, results, progress, stream) -> Store:
    """Write (the client's tables) or commit (the workers' reports) each chunk as it comes, with the
    progress line; then drop the attempts never reported (a worker that died after writing)."""
    engine.report_moved(ready.moved, stream)
    store = ready.store
    bar = Progress(ready.total, ready.done, label=ready.spec.name, stream=stream) if progress else None

    def written(a: int, b: int) -> None:
        if bar:
            bar.update(ready.robots(a, b))

    def reports():
        for a, b, payload in results:
            if ready.lock is not None:
                ready.lock.check()  # an object store's lease lost: another run may be writing now
            if isinstance(payload, dict):
                yield payload
            else:  # the tables: written here, one at a time (encoding is CPU work, not waiting)
                store.write(a, b, *payload, ready.meta)
                written(a, b)

    commit_all(store, reports(), lambda report: written(report["start"], report["stop"]))
    store.clean_staged()
    if bar:
        bar.close()
    return store


COMMITTERS = 8  # commits at once: one on an object store is 5 requests, mostly waiting (docs/dask.md)


def commit_all(store: Store, reports, done=lambda report: None, threads: int = COMMITTERS) -> None:
    """`store.commit` each report as `reports` yields it, up to `threads` at once, calling
    `done(report)` here after each. The first failure cancels the commits not yet started and is
    raised once those running have ended, so nothing is written after this returns or raises."""
    from concurrent.futures import FIRST_COMPLETED, ThreadPoolExecutor, wait

    with ThreadPoolExecutor(threads, thread_name_prefix="passwmr-commit") as pool:
        running: dict = {}

        def settle(block: bool) -> None:
            finished, _ = wait(running, timeout=None if block else 0, return_when=FIRST_COMPLETED)
            for future in finished:
                report = running.pop(future)
                future.result()
                done(report)

        try:
            for report in reports:
                running[pool.submit(store.commit, report)] = report
                settle(block=len(running) >= 2 * threads)
            while running:
                settle(block=True)
        except BaseException:
            for future in running:
                future.cancel()
            raise


def _shared(root) -> str:
    """`root` as workers elsewhere name it: the URL, or the absolute path."""
    return str(root) if isinstance(root, Url) else str(Path(root).absolute())


def _results(client, kind: engine.Kind, ready: engine.Plan, pace: tuple, task, args: tuple):
    """Yield (start, stop, payload) as tasks `task(kind, text, start, stop, threads, *args)` finish,
    keeping a bounded number in flight; every worker's versions are checked.
    `pace` is (threads, in_flight, patience) of `run`."""
    distributed = _distributed()
    threads, in_flight, patience = pace
    text, key = ready.spec.to_toml(), spec_key(ready.spec)
    # Two clients asking for one chunk share its task when the client writes (the result is data).
    # A writing task is this run's own: its attempt is staged for this run to commit, and a run
    # before it (a killed client whose tasks the scheduler still holds) cleaned its staging away.
    name = f"chunk-{key}" if task is compute_chunk else f"write-{key}-{uuid.uuid4().hex[:8]}"
    todo = iter(ready.todo)
    pending: dict[str, tuple[object, int, int]] = {}  # task key -> (future, start, stop)
    # with_results: the client fetches finished results in the background while it writes
    finished = distributed.as_completed(loop=client.loop, with_results=True, raise_errors=False)
    limit, looked = 0, -float("inf")

    def top_up() -> None:
        nonlocal limit, looked
        if in_flight is None and time.monotonic() - looked > _REFRESH:  # the cluster may scale
            limit, looked = max(4, 2 * sum(client.nthreads().values())), time.monotonic()
        while len(pending) < (in_flight or limit):
            chunk = next(todo, None)
            if chunk is None:
                return
            a, b = chunk
            future = client.submit(task, kind.noun, text, a, b, threads, *args, key=f"passwmr-{name}-{a}-{b}")
            pending[future.key] = (future, a, b)
            finished.add(future)

    try:
        top_up()
        for future, result in _arrivals(finished, client, patience):
            _, a, b = pending[future.key]
            if future.status == "cancelled" or isinstance(result, BaseException):
                raise _Lost(f"{kind.noun} {a}..{b - 1}: the task was {future.status} ({_one_line(result)})")
            if future.status == "error":  # left in `pending`, so released below like the rest
                _, exc, traceback = result
                if isinstance(exc, distributed.KilledWorker):
                    raise PasswmrError(
                        f"{kind.noun} {a}..{b - 1}: workers kept dying while running this chunk ({exc}); "
                        "running out of memory is the usual cause: use a smaller --chunk or give "
                        "each worker more memory, then rerun to resume"
                    ) from None
                if isinstance(exc, PasswmrError):  # a worker's one-line refusal
                    raise exc from None
                raise exc.with_traceback(traceback)
            del pending[future.key]
            future.release()
            payload, remote, host = result
            _check_versions(ready.run, remote, host)
            yield a, b, payload
            top_up()
    finally:  # stopped early (an error, Ctrl-C): drop what is still queued or running
        if pending:
            try:
                client.cancel([future for future, _, _ in pending.values()])
            except Exception:  # the scheduler may be gone: nothing is left to cancel
                pass


def _arrivals(finished, client, patience: float | None):
    """(future, result) pairs of `finished` (an as_completed with results) as they arrive, as
    iterating it gives them, but raising _Stranded once the cluster has had no worker for
    `patience` seconds: a scheduler whose workers all died keeps the tasks queued and never fails them."""
    alone_since, looked = None, -float("inf")
    while not finished.is_empty():
        if finished.has_ready():
            yield next(finished)
            continue
        now = time.monotonic()
        if patience is not None and now - looked >= _REFRESH:
            looked = now
            if client.nthreads():
                alone_since = None
            elif alone_since is None:
                alone_since = now
            elif now - alone_since >= patience:
                raise _Stranded(f"the Dask cluster has had no worker for {patience:g} s")
        time.sleep(0.01)  # as_completed's own iteration polls too (every 0.1 s)


class _Lost(Exception):
    """A chunk's future came back cancelled: the scheduler forgot it (restarted, killed) or
    another client cancelled it."""


class _Stranded(_Lost):
    """The cluster has had no worker for longer than the run's patience."""


def _lost(exc: BaseException) -> bool:
    """Whether an exception out of the cluster means the cluster is gone or dropped our tasks."""
    if isinstance(exc, (_Lost, OSError, TimeoutError)):
        return True
    names = {cls.__name__ for cls in type(exc).__mro__}
    return bool(names & {"CancelledError", "FutureCancelledError", "CommClosedError", "StreamClosedError"})


def _one_line(exc) -> str:
    lines = str(exc).strip().splitlines()
    return lines[0] if lines else type(exc).__name__


def _check_versions(run: dict, remote: dict, host: str) -> None:
    differ = [f"{k} {v} there, {run.get(k)} in the sweep" for k, v in remote.items() if run.get(k) != v]
    if differ:
        raise PasswmrError(
            f"a worker on {host} could change the numbers: " + ", ".join(differ)
            + "; install the sweep's versions on every worker"
        )  # fmt: skip


def _announce(client) -> None:
    info = client.scheduler_info()
    text = f"dask: {client.scheduler.address}, {len(info.get('workers', {}))} workers now"
    if "dashboard" in info.get("services", {}):  # served only where bokeh is installed
        text += f", dashboard {client.dashboard_link}"
    print(text, file=sys.stderr)


def _distributed():
    try:
        import distributed
    except ImportError as exc:
        raise DaskMissingError(
            f"--dask needs dask.distributed ({exc}): pip install 'passwmr[dask]' "
            "(or pip install dask distributed)"
        ) from None
    return distributed
