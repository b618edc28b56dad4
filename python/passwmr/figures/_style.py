"""One look for every figure: a serif, paper-like style, the colours of the paper's entities, saving."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import matplotlib as mpl

# The command line writes files only: Agg, unless a backend was chosen (MPLBACKEND, which ipykernel
# sets to its inline backend) or IPython runs, where figures must keep showing inline.
if "MPLBACKEND" not in os.environ and "IPython" not in sys.modules:
    mpl.use("Agg")

import matplotlib.pyplot as plt

RC = {
    "font.family": "serif",
    "font.serif": ["STIXGeneral", "DejaVu Serif"],
    "mathtext.fontset": "stix",
    "font.size": 9.5,
    "axes.titlesize": 10,
    "axes.labelsize": 10,
    "axes.linewidth": 0.7,
    "axes.grid": True,
    "grid.color": "0.88",
    "grid.linewidth": 0.5,
    "xtick.direction": "in",
    "ytick.direction": "in",
    "xtick.top": True,
    "ytick.right": True,
    "legend.fontsize": 8,
    "legend.framealpha": 0.92,
    "legend.edgecolor": "0.8",
    "lines.linewidth": 1.2,
    "savefig.dpi": 170,
    "savefig.bbox": "tight",
    "savefig.pad_inches": 0.05,
}

# the paper's entities, one colour each
M1 = "#1f5fa8"  # submanifold M_1 and its strip
M2 = "#c0392b"  # submanifold M_2 and its strip
LEVEL = "#2e8b57"  # the level set L = {phi_v <= delta_o^2}
PATH = "viridis"  # the (x, y) path, coloured by time
SWITCH = "#222222"  # switching points
ENTER = "#e67e22"  # entry into L
REF = "#8e44ad"  # the rotating reference theta_ref


def style():
    """The context in which every figure is built and saved (text takes its font when created)."""
    _load_backend()
    return mpl.rc_context(RC)


def _load_backend() -> None:
    """Load pyplot's backend once. In a notebook, loading the inline backend is what registers the
    inline display of Figure objects; our figures are built without pyplot (returned, shown once)
    and would otherwise print as text."""
    if not _LOADED:
        plt.close(plt.figure())
        _LOADED.append(True)


_LOADED: list[bool] = []


def save(fig, path: Path) -> Path:
    """Write fig to path (PNG) and close it."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)
    return path
