"""Monte Carlo sweeps: a TOML spec, a resumable chunked run, a parquet dataset, summaries, plots.

From a notebook or a script::

    import passwmr
    data = passwmr.sweep.run("sweeps/default.toml", "runs/default")   # a progress bar; resumable
    data.robots                     # one row per robot (the data dictionary lists every column)
    from passwmr.sweep.summarize import summarize
    print(summarize(data))      # what `passwmr summarize runs/default` prints

    spec = passwmr.sweep.Spec.from_dict({"sweep": {"samples": 64}, "initial": {...}, ...})
    data = passwmr.sweep.run(spec, "runs/mine", progress=False)

The modules, for developers:

    spec.py, distributions.py   the spec: parsing, validation, canonical TOML
    sampling.py                 which robot gets which values (a function of (seed, robot id))
    bounds.py                   Theorem 1's hypotheses and claims per robot
    engine.py                   the kind-free engine: plan, resume, validation, the writer
    runner.py                   the robot kind (one row per robot); estimate.py, a sweep's size
    progress.py                 the progress line of the command line
    distributed.py              the same chunks as Dask tasks (`passwmr sweep --dask`), either kind
    team_spec.py, team_sampling.py, team.py, team_plots.py
                                sweeps of teams (a spec with a [team] table, Sec. V): the team kind
    dataset.py                  the files on disk and reading them back
    storage.py                  where they live: a directory or an fsspec URL (s3://...), its lock
    summarize.py, plots.py      reading results

Submodules are imported on first use, so `import passwmr` stays light (pyarrow, scipy and
matplotlib load only when a sweep is touched).
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import os

    from .dataset import Dataset
    from .spec import Spec
    from .team import TeamDataset
    from .team_spec import TeamSpec

_LAZY = {
    "Dataset": "dataset",
    "TeamDataset": "team",
    "Spec": "spec",
    "TeamSpec": "team_spec",
    "parse": "spec",
    "parse_file": "spec",
}

__all__ = [
    "Dataset", "Spec", "TeamDataset", "TeamSpec", "from_dict", "from_file", "load", "parse", "parse_file",
    "run",
]  # fmt: skip


def load(root: str | os.PathLike[str]) -> Dataset | TeamDataset:
    """Read the sweep in directory `root`.

    Parameters
    ----------
    root : str or Path
        A directory written by ``passwmr sweep`` or ``passwmr.sweep.run``. A sweep still running
        (or interrupted) is read over its finished chunks; ``.complete`` says whether it is whole.

    Returns
    -------
    Dataset or TeamDataset
        A robot sweep: ``.robots`` (one row per robot, by robot id), ``.switches`` (the switch log
        of every robot, up to ``sweep.log_switches`` each), ``.spec``, ``.run`` (versions, seed,
        start time) and ``.rerun(robot)``. A team sweep: ``.teams`` instead of ``.robots``.

    Raises
    ------
    passwmr.InvalidInputError
        `root` holds no sweep (no sweep.toml), or no chunk has finished yet.
    """
    from . import dataset
    from .storage import location

    kind = _kind_of_dir(location(root))  # a directory or an fsspec URL
    store = kind.parts(root)
    return kind.dataset(store.root, *dataset.read(store))


def _kind_of_dir(root: Path):
    """The kind of the sweep in `root` by its sweep.toml (robots if there is none: reading says so)."""
    from .dataset import SPEC_FILE

    path = root / SPEC_FILE
    return _kind(path.read_text() if path.is_file() else "")


def _kind(text_or_data):
    """The engine's kind (engine.Kind) of a spec's TOML text or tables: teams if it has a [team] table."""
    from .spec import is_team_spec

    if is_team_spec(text_or_data):
        from .team import TEAMS

        return TEAMS
    from .runner import ROBOTS

    return ROBOTS


def from_file(path: str | os.PathLike[str]) -> Spec | TeamSpec:
    """Read and validate a spec file (TOML): a Spec, or a TeamSpec if it has a [team] table.

    `sweep.name` defaults to the file's stem. Every refusal names its key (docs: "Sweeps").
    """
    from . import spec

    text, name = spec.read_file(path)
    return _kind(text).parse(text, default_name=name)


def from_dict(data: Mapping[str, object], *, name: str = "sweep") -> Spec | TeamSpec:
    """Validate a spec given as nested dictionaries, the tables of the TOML file
    (``{"sweep": {...}, "params": {...}, "initial": {...}}``): a Spec, or a TeamSpec with a "team" table.

    `name` is used when ``data["sweep"]`` has no name.
    """
    data = {k: dict(v) if isinstance(v, Mapping) else v for k, v in data.items()}
    return _kind(data).parse(data, default_name=name)


def run(spec_or_path: str | os.PathLike[str] | Spec | TeamSpec | Mapping[str, object],
        out: str | os.PathLike[str], *, progress: bool = True, threads: int | None = None,
        dask: object = None, chunk: int | None = None, write_on: str | None = None,
        patience: float | None = 300.0) -> Dataset | TeamDataset:  # fmt: skip
    """Run (or finish) a sweep into directory `out` and return it read back, as `load(out)` does.

    Parameters
    ----------
    spec_or_path : str, Path, Spec, TeamSpec or mapping
        A spec file (TOML), a parsed spec (``Spec.from_file``, ``Spec.from_dict``) or the spec's
        tables as dictionaries.
    out : str or Path
        The dataset directory. Rerun with the same spec to finish an interrupted sweep; a directory
        holding another sweep is refused, naming the keys that differ.
    progress : bool, default True
        Show a progress bar (tqdm's auto mode: a widget in a notebook where ipywidgets is
        installed, a text bar on stderr elsewhere); with Dask, the command line's progress line.
    threads : int or None, default None
        Threads of the core; None uses every core (with `dask`: per task, default 1). The dataset
        does not depend on it.
    dask : str, distributed.Client or None, default None
        Run the chunks as Dask tasks: "local:N" (a LocalCluster of N worker processes), a
        scheduler address, a scheduler file, or a Client (needs ``pip install "passwmr[dask]"``).
        The dataset is the same as without.
    chunk : int or None
        Robots per chunk (default: about 6.7e7 robot-steps, a power of two from 1024 to 65536
        robots; 1024 with `dask`), teams for a team sweep (64): the unit of resume and of writing.
        The dataset does not depend on it.
    write_on : "client", "workers" or None, default None
        With `dask`, who writes the parts: this process, or each worker its own chunks, committed
        from their reports (`out` must then be reachable from every worker: a shared directory or
        an fsspec URL). None: "workers" for a URL, "client" for a directory (docs/dask.md).
    patience : float or None, default 300
        With `dask`, seconds the cluster may have no worker before the run stops with a
        PasswmrError, keeping what is committed; None waits forever.

    Returns
    -------
    Dataset or TeamDataset
        The same object as ``passwmr.load(out)``.
    """
    from ..errors import InvalidInputError
    from . import engine
    from .team_spec import TeamSpec

    parsed = _spec(spec_or_path)
    kind = _kind({"team": {}} if isinstance(parsed, TeamSpec) else {})
    if dask is not None:  # robots or teams: distributed.py takes the kind's default chunk
        from . import distributed

        distributed.run(parsed, out, dask, chunk=chunk, threads=1 if threads is None else threads,
                        progress=progress, write_on=write_on, patience=patience)  # fmt: skip
        return load(out)
    if write_on is not None:
        raise InvalidInputError(f"write_on = {write_on!r}: only with dask (a local run writes itself)")
    with engine.plan(kind, parsed, out, chunk=chunk, threads=threads) as ready:
        bar = _bar(ready.total, ready.done, parsed.name) if progress else None
        design = kind.design(parsed)
        chunks = (
            (a, b, *engine.simulate_chunk(kind, parsed, a, b, design, threads=threads)) for a, b in ready.todo
        )
        engine.write(ready, chunks, progress=False, bar=bar)
    return load(out)


def _spec(value):
    from ..errors import InvalidInputError
    from .spec import Spec
    from .team_spec import TeamSpec

    if isinstance(value, Spec | TeamSpec):
        return value
    if isinstance(value, str | Path):
        return from_file(value)
    if isinstance(value, Mapping):
        return from_dict(value)
    raise InvalidInputError(
        f"spec_or_path = {type(value).__name__}: expected a spec file, a Spec or a mapping of its tables"
    )


def _bar(total: int, done: int, label: str):
    from tqdm.auto import tqdm

    return tqdm(total=total, initial=done, desc=label, unit="robot", file=sys.stderr)


def _constructors(cls):
    """Spec.from_file and Spec.from_dict (thin constructors over the parsers of spec.py and team.py)."""
    if not hasattr(cls, "from_file"):
        cls.from_file = staticmethod(from_file)
        cls.from_dict = staticmethod(from_dict)
    return cls


def __getattr__(name: str):
    if name in _LAZY:
        value = getattr(importlib.import_module(f"{__name__}.{_LAZY[name]}"), name)
        return _constructors(value) if name in ("Spec", "TeamSpec") else value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
