"""`passwmr summarize DIR`: what a sweep found, and which robots (or teams) contradict Theorem 1."""

from __future__ import annotations


def register(subparsers) -> None:
    p = subparsers.add_parser("summarize", help="print the summary of a sweep dataset (robots or teams)")
    p.add_argument("dir", metavar="DIR", help="a directory written by passwmr sweep")
    p.set_defaults(run=run)


def run(args) -> int:
    from ..sweep.dataset import load
    from ..sweep.summarize import summarize

    print(summarize(load(args.dir)))
    return 0
