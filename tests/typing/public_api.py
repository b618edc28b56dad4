"""How a user's code calls the public API, checked by mypy --strict (tests/test_typing.py).

Never run: mypy reads it. assert_type fails the check when an annotation drifts from what the
API returns; --disallow-untyped-calls fails it when a public function loses its annotations.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
import pandas as pd
from typing_extensions import assert_type

import passwmr
from passwmr.errors import InvalidInputError, PasswmrError


def robots() -> None:
    result = passwmr.simulate({"x0": np.linspace(-1, 1, 8), "k_v": 2.0}, dt=1e-3, t_end=5.0)
    assert_type(result, passwmr.Result)
    assert_type(result.summary, pd.DataFrame)
    assert_type(result.trajectory, pd.DataFrame | None)
    frame = pd.DataFrame({"x0": [0.5], "y0": [1.0]})
    assert_type(passwmr.simulate(frame, supervisor="dwell", threads=2), passwmr.Result)


def teams() -> None:
    result = passwmr.simulate_team({"team": [0, 0], "robot": [0, 1]}, graph="complete")
    assert_type(result, passwmr.TeamResult)


def bound() -> None:
    c_m = passwmr.cm_bound(1.0, 0.0, np.pi / 2, 0.3, 0.01)
    assert_type(c_m, float | npt.NDArray[np.float64])


def errors() -> None:
    try:
        passwmr.simulate({"k_v": -1.0})
    except InvalidInputError as exc:
        assert_type(exc.column, str | None)
        assert_type(exc.row, int | None)
        assert isinstance(exc, PasswmrError)


def plots() -> None:
    from matplotlib.figure import Figure

    import passwmr.plot

    result = passwmr.simulate({"x0": 0.5, "y0": 1.0}, record_every=10)
    assert_type(passwmr.plot.path(result, 0), Figure)
    assert_type(passwmr.plot.series(result), Figure)
    assert_type(passwmr.plot.quantiles(result, "phi", q=(0.1, 0.5, 0.9)), Figure)


def presets() -> None:
    import passwmr.presets

    preset = passwmr.presets.get("fig4")
    assert_type(preset.run(record_every=10), passwmr.Result | passwmr.TeamResult)


def sweeps(tmp: str) -> None:
    import passwmr.sweep
    from passwmr.sweep import Dataset, Spec, TeamDataset, TeamSpec

    spec = passwmr.sweep.from_file("sweeps/default.toml")
    assert_type(spec, Spec | TeamSpec)
    assert_type(passwmr.sweep.run(spec, tmp, progress=False), Dataset | TeamDataset)
    assert_type(passwmr.load(tmp), Dataset | TeamDataset)
