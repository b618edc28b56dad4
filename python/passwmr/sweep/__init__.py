"""Monte Carlo sweeps: a TOML spec, a resumable chunked run, a parquet dataset, summaries, plots.

    spec.py, distributions.py   the spec: parsing, validation, canonical TOML
    sampling.py                 which robot gets which values (a function of (seed, robot id))
    bounds.py                   Theorem 1's hypotheses and claims per robot
    runner.py, progress.py      chunks, resume, the progress line
    distributed.py              the same chunks as Dask tasks (`passwmr sweep --dask`)
    team.py                     sweeps of teams (a spec with a [team] table, Sec. V)
    dataset.py                  the files on disk and `load`
    summarize.py, plots.py      reading results

Submodules are imported on first use, so `import passwmr` stays light (pyarrow, scipy and
matplotlib load only when a sweep is touched).
"""

from __future__ import annotations

import importlib

_LAZY = {
    "Dataset": "dataset",
    "Spec": "spec",
    "parse": "spec",
    "parse_file": "spec",
    "run": "runner",
}

__all__ = ["Dataset", "Spec", "load", "parse", "parse_file", "run"]


def load(root):
    """Read the sweep in directory `root`: `.robots`, `.switches` (DataFrames) and `.spec`."""
    from .dataset import load as _load

    return _load(root)


def __getattr__(name: str):
    if name in _LAZY:
        return getattr(importlib.import_module(f"{__name__}.{_LAZY[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
