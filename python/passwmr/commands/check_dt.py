"""`passwmr check-dt DIR`: rerun a sample of a sweep's robots (or teams) at dt and dt/2 and say, per arm, what
the step decides (python/passwmr/sweep/check_dt.py)."""

from __future__ import annotations


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "check-dt",
        help="rerun a sample of a sweep at dt/2: how much of what it found the step decides",
        description="Rerun a random sample of a sweep's robots, or of a team sweep's teams (FRACTION "
        "of them, at least MINIMUM) at the sweep's dt and at dt/2 and print, per arm, the share whose "
        "status, n_switch, settled flag or any claim flag changes, the largest change of t_enter and "
        "the energy drift. The table is written to DIR/dt-check.parquet, which passwmr summarize then "
        "shows.",
    )
    p.add_argument("dir", metavar="DIR", help="a directory written by passwmr sweep")
    p.add_argument("--fraction", type=float, default=0.01, help="share of the robots to rerun (default 0.01)")
    p.add_argument("--minimum", type=int, default=200, help="rerun at least this many robots (default 200)")
    p.add_argument("--seed", type=int, default=0, help="seed of the sample (default 0)")
    p.add_argument("--threads", type=int, default=None, help="threads of the runs (default: all cores)")
    p.set_defaults(run=run)


def run(args) -> int:
    from ..sweep import check_dt, load

    data = load(args.dir)
    table = check_dt.check_dt(
        data, fraction=args.fraction, minimum=args.minimum, seed=args.seed, threads=args.threads
    )
    path = check_dt.write(data, table)
    print(f"dt check of {args.dir} (written to {path}):")
    print("\n".join(check_dt.text(table, "teams" if check_dt.is_team(data) else "robots")))
    return 0
