"""`passwmr sweep SPEC.toml --out DIR`: run a Monte Carlo sweep into a parquet dataset, resumably."""

from __future__ import annotations

import sys


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "sweep",
        help="run a sweep spec (TOML) into a parquet dataset; rerun the same command to resume",
        description="Run the robots of a sweep spec in chunks into DIR (robots/, switches/, sweep.toml). "
        "Killed or interrupted, the same command finishes the remaining chunks; the result does not "
        "depend on --chunk or --threads.",
    )
    p.add_argument("spec", help="the sweep specification (TOML), e.g. sweeps/default.toml")
    p.add_argument("--out", required=True, metavar="DIR", help="the dataset directory")
    p.add_argument("--chunk", type=int, default=1024, help="robots per chunk (default 1024)")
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
        "scheduler address (tcp://host:8786) or a scheduler file (*.json); this process writes DIR, "
        "the same dataset as without --dask (docs/dask.md; needs pip install 'passwmr[dask]')",
    )
    p.add_argument("--no-progress", action="store_true", help="print no progress line")
    p.add_argument("--summary", action="store_true", help="print the summary when done")
    p.set_defaults(run=run)


def run(args) -> int:
    from ..sweep import dataset, runner, sampling, spec
    from ..sweep.summarize import summarize

    parsed = spec.parse_file(args.spec)
    print(f"{parsed.name}: {sampling.describe(parsed)} -> {args.out}", file=sys.stderr)
    for note in parsed.notes():
        print(f"note: {note}", file=sys.stderr)
    if args.dask is None:
        runner.run(parsed, args.out, chunk=args.chunk, threads=args.threads, progress=not args.no_progress)
    else:
        from ..sweep import distributed

        threads = 1 if args.threads is None else args.threads
        distributed.run(
            parsed, args.out, args.dask, chunk=args.chunk, threads=threads, progress=not args.no_progress
        )
    if args.summary:
        print(summarize(dataset.load(args.out)))
    return 0
