"""`passwmr summarize DIR`: what a sweep found, and which robots (or teams) contradict Theorem 1."""

from __future__ import annotations


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "summarize",
        help="print the summary of a sweep dataset (robots or teams)",
        description="Print what a sweep found, per arm: status counts, how many entered the level set L "
        "and settled, quantiles of n_switch and t_enter, and for the robots to which Theorem 1 applies "
        "how many contradict each claim, with a robot id to rerun. Robots not yet in L at t_end are "
        "counted apart (censored by the finite horizon), as are saturated switch counts. A sweep still "
        "running is summarized over its finished chunks and marked INCOMPLETE.",
    )
    p.add_argument("dir", metavar="DIR", help="a directory written by passwmr sweep (or passwmr.sweep.run)")
    p.set_defaults(run=run)


def run(args) -> int:
    from ..sweep import load
    from ..sweep.summarize import summarize

    print(summarize(load(args.dir)))
    return 0
