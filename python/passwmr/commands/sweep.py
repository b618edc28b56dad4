"""`passwmr sweep SPEC.toml --out DIR`: run a Monte Carlo sweep into a parquet dataset, resumably.

A spec with a [team] table is a sweep of teams (passwmr.sweep.team): the same command, layout,
resume and summary, one row per team."""

from __future__ import annotations

import os
import sys
from pathlib import Path


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "sweep",
        help="run a sweep spec (TOML) into a parquet dataset; rerun the same command to resume",
        description="Run the robots (or, for a spec with a [team] table, the teams) of a sweep spec in "
        "chunks into DIR (robots/ or teams/, switches/, sweep.toml). Killed or interrupted, the same "
        "command finishes the remaining chunks; the result does not depend on --chunk or --threads.",
    )
    p.add_argument("spec", help="the sweep specification (TOML), e.g. sweeps/default.toml")
    p.add_argument(
        "--out",
        required=True,
        metavar="DIR",
        help="the dataset: a directory, or an fsspec URL (s3://bucket/run, file:///shared/run; "
        "credentials from the usual places, e.g. AWS_* variables)",
    )
    p.add_argument(
        "--chunk",
        type=int,
        default=None,
        help="robots per chunk (default: ~6.7e7 robot-steps, 1024 to 65536); teams for a team sweep (64)",
    )
    p.add_argument(
        "--threads",
        type=int,
        default=None,
        help="threads of the core (default: every core; with --dask, per task, default 1)",
    )
    p.add_argument(
        "--dask",
        metavar="CLUSTER",
        default=None,
        help="run the chunks as Dask tasks: local:N (a LocalCluster of N worker processes), a "
        "scheduler address (tcp://host:8786) or a scheduler file (*.json); the same dataset as "
        "without --dask (docs/dask.md; needs pip install 'passwmr[dask]')",
    )
    p.add_argument(
        "--write-on",
        choices=("client", "workers"),
        default=None,
        help="with --dask, who writes the parts: this process (client; the default for a directory) or "
        "each worker its own chunks, committed by this process from their reports (workers; the "
        "default for a URL; needs --out reachable from every worker)",
    )
    p.add_argument(
        "--patience",
        type=float,
        default=None,
        metavar="SECONDS",
        help="with --dask, how long the cluster may have no worker before the run stops, keeping what "
        "is committed (default 300; 0 waits forever, e.g. for an adaptive cluster's queued jobs)",
    )
    p.add_argument(
        "--yes",
        action="store_true",
        help=f"run even a sweep above the size limit ({MAX_ROBOT_STEPS:.0e} robot-steps, or more disk than"
        " is free): the size is printed before every run",
    )
    p.add_argument("--no-progress", action="store_true", help="print no progress line")
    p.add_argument("--summary", action="store_true", help="print the summary when done")
    p.set_defaults(run=run)


def run(args) -> int:
    from ..errors import PasswmrError
    from ..sweep import load
    from ..sweep.summarize import summarize

    try:
        if _is_team(args.spec):
            _run_team(args)
        else:
            _run_robots(args)
    except MemoryError as exc:  # an estimate that fell short: say so in one line
        if isinstance(exc, PasswmrError):
            raise
        raise PasswmrError(
            f"out of memory ({exc or 'an allocation failed'}); the finished chunks are kept in {args.out}:"
            " rerun with a smaller --chunk or fewer --threads"
        ) from None
    except OSError as exc:  # a file the store does not write itself (the spec, a temporary)
        raise PasswmrError(f"{exc.filename or args.out}: {exc.strerror or exc}") from None
    if args.summary:
        print(summarize(load(args.out)))
    return 0


def _numbers(args, default_chunk: int) -> tuple[int, int | None]:
    """--chunk and --threads checked before anything runs."""
    from .._simulate import MAX_THREADS, integer

    chunk = integer("--chunk", default_chunk if args.chunk is None else args.chunk, 1, 1 << 24)
    threads = None if args.threads is None else integer("--threads", args.threads, 1, MAX_THREADS)
    return chunk, threads


MAX_ROBOT_STEPS = 10**12  # about a core-day at the measured 10 M robot-steps/s (docs/dask.md)


def _check_size(args, size, cores) -> None:
    """Print the sweep's size; refuse one above the limit (or needing more disk than is free)
    unless --yes."""
    import shutil

    from .._simulate import size as shown
    from ..errors import InvalidInputError
    from ..sweep.storage import Url, location

    print(size.describe(cores), file=sys.stderr)
    if args.yes:
        return
    where = location(args.out)
    if isinstance(where, Url):
        free = float("inf")  # an object store's room is not ours to measure
    else:
        where = where.absolute()
        while not where.exists():
            where = where.parent
        free = shutil.disk_usage(where).free
    if size.robot_steps > MAX_ROBOT_STEPS:
        raise InvalidInputError(
            f"{args.spec}: {size.robot_steps:.3g} robot-steps, more than the {MAX_ROBOT_STEPS:.0e} a sweep"
            " runs without --yes; check sweep.samples, replicates, the grids and t_end/dt, or pass --yes"
        )
    if size.disk > free:
        raise InvalidInputError(
            f"--out {args.out}: the dataset needs about {shown(size.disk)}, {shown(free)} are free there;"
            " make room, lower sweep.log_switches, or pass --yes"
        )


def _is_team(path: str) -> bool:
    from ..sweep.spec import is_team_spec

    try:
        return is_team_spec(Path(path).read_text())
    except OSError:
        return False  # the single-robot parser names the unreadable file


def _run_robots(args) -> None:
    from ..sweep import runner, sampling, spec

    parsed = spec.parse_file(args.spec)
    print(f"{parsed.name}: {sampling.describe(parsed)} -> {args.out}", file=sys.stderr)
    for note in parsed.notes():
        print(f"note: {note}", file=sys.stderr)
    # the Dask path keeps 1024-robot chunks: a task per chunk spreads the work over the workers
    chunk = 1024 if args.dask is not None else runner.default_chunk(parsed)
    _run_parsed(args, parsed, chunk, runner.estimate, runner.run)


def _write_on_needs_dask(args) -> None:
    from ..errors import InvalidInputError

    if args.write_on is not None and args.dask is None:
        raise InvalidInputError(f"--write-on {args.write_on}: only with --dask (a local run writes itself)")
    if args.patience is not None and args.dask is None:
        raise InvalidInputError(
            f"--patience {args.patience:g}: only with --dask (a local run has no workers to wait for)"
        )
    if args.patience is not None and args.patience < 0:
        raise InvalidInputError(f"--patience {args.patience:g}: must be >= 0 seconds (0 waits forever)")


def _run_team(args) -> None:
    from ..sweep import team

    parsed = team.parse_file(args.spec)
    robots = int(team.sizes(parsed).sum())
    print(f"{parsed.name}: {team.describe(parsed, robots)} -> {args.out}", file=sys.stderr)
    for note in parsed.notes():
        print(f"note: {note}", file=sys.stderr)
    _run_parsed(args, parsed, 64, team.estimate, team.run)


def _run_parsed(args, parsed, default_chunk: int, estimate, run_here) -> None:
    """Check the numbers and the size, then run here or on Dask (robots or teams alike)."""
    chunk, threads = _numbers(args, default_chunk)
    _write_on_needs_dask(args)
    cores = (threads or os.cpu_count()) if args.dask is None else None
    _check_size(args, estimate(parsed, chunk), cores)
    if args.dask is None:
        run_here(parsed, args.out, chunk=chunk, threads=args.threads, progress=not args.no_progress)
    else:
        _on_dask(args, parsed, chunk)


def _on_dask(args, parsed, chunk: int) -> None:
    from ..sweep import distributed

    threads = 1 if args.threads is None else args.threads
    patience = distributed.PATIENCE if args.patience is None else (args.patience or None)
    distributed.run(
        parsed, args.out, args.dask, chunk=chunk, threads=threads, progress=not args.no_progress,
        write_on=args.write_on, patience=patience,
    )  # fmt: skip
