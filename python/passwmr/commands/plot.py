"""`passwmr plot DIR --out FIGDIR`: the figures of a sweep dataset as PNGs."""

from __future__ import annotations


def register(subparsers) -> None:
    p = subparsers.add_parser("plot", help="draw the figures of a sweep dataset (PNG)")
    p.add_argument("dir", metavar="DIR", help="a directory written by passwmr sweep")
    p.add_argument("--out", required=True, metavar="FIGDIR", help="where to write the PNGs")
    p.add_argument(
        "--heatmap", nargs=2, metavar=("X", "Y"), default=None,
        help="the two swept columns of the heatmap (default: [plot] heatmap of the spec)",
    )  # fmt: skip
    p.set_defaults(run=run)


def run(args) -> int:
    from ..sweep.dataset import load
    from ..sweep.plots import plot_all

    for path in plot_all(load(args.dir), args.out, tuple(args.heatmap) if args.heatmap else None):
        print(path)
    return 0
