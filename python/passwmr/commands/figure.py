"""`passwmr figure fig4|fig5|rotating|cm_bound|all --out DIR`: the paper-style figures as PNGs."""

from __future__ import annotations

import time
from pathlib import Path


def register(subparsers) -> None:
    from ..figures import NAMES

    p = subparsers.add_parser(
        "figure",
        help="draw the paper's figures from the presets (PNG files)",
        description="Run the presets (passwmr.presets) and draw the paper-style figures as PNG files: "
        "fig4, fig5 (Sec. IV: path with the submanifolds, their strips, the level set and the numbered "
        "switches, and the time series), rotating (the rotating submanifold and its comparison with "
        "fig5), cm_bound (Fig. 3 and the bound (15)) and fig6 (the team of Sec. V).",
    )
    p.add_argument("names", nargs="+", choices=(*NAMES, "all"), metavar="NAME",
                   help=f"one or more of {', '.join(NAMES)}, or all")  # fmt: skip
    p.add_argument("--out", type=Path, required=True, help="directory for the PNG files (created if needed)")
    p.set_defaults(run=run)


def run(args) -> int:
    from ..figures import NAMES, render

    names = list(NAMES) if "all" in args.names else list(dict.fromkeys(args.names))
    for name in names:
        start = time.perf_counter()
        paths = render(name, args.out)
        print(f"{name}: {', '.join(str(p) for p in paths)}  [{time.perf_counter() - start:.1f} s]")
    return 0
