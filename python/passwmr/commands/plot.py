"""`passwmr plot DIR --out FIGDIR`: the figures of a sweep dataset as PNGs."""

from __future__ import annotations


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "plot",
        help="draw the figures of a sweep dataset (PNG)",
        description="Write the figures of a sweep dataset as PNG files into FIGDIR and print their paths: "
        "for a robot sweep a heatmap over two swept columns, the ratio of (13) against c_m, and "
        "histograms of n_switch and t_enter; for a team sweep, its figures by team size.",
    )
    p.add_argument("dir", metavar="DIR", help="a directory written by passwmr sweep (or passwmr.sweep.run)")
    p.add_argument("--out", required=True, metavar="FIGDIR", help="where to write the PNGs (created)")
    p.add_argument(
        "--heatmap", nargs=2, metavar=("X", "Y"), default=None,
        help="the two swept columns of the heatmap (default: [plot] heatmap of the spec)",
    )  # fmt: skip
    p.set_defaults(run=run)


def run(args) -> int:
    from ..sweep import load
    from ..sweep.plots import plot_all
    from ..sweep.team import TeamDataset
    from ..sweep.team_plots import plot_all as plot_teams

    data = load(args.dir)
    if isinstance(data, TeamDataset):  # a team sweep (Sec. V) has figures of its own
        paths = plot_teams(data, args.out)
    else:
        paths = plot_all(data, args.out, tuple(args.heatmap) if args.heatmap else None)
    for path in paths:
        print(path)
    return 0
