"""Shrinking a counterexample, as property-based testing shrinks a failing input: the searched
columns rounded to as few significant digits as still give a counterexample (in the box, with the
hypotheses holding and the run "ok").

First every searched column to k digits at once, k = 1..8 (one batch), the fewest that still
fails; then each column in turn to fewer digits than that (one small batch per column), keeping
the fewest that still fails. Each candidate is a full simulation, counted apart from the search's
budget."""

from __future__ import annotations

import numpy as np
import pandas as pd

from .._robots import COLUMNS
from .box import Box
from .evaluate import evaluate_columns

MAX_DIGITS = 8


def round_significant(x: float, digits: int) -> float:
    if x == 0 or not np.isfinite(x):
        return x
    return float(f"{x:.{digits - 1}e}")


def shrink(box: Box, row: pd.Series, claim: str, first: int, *, threads: int | None = None):
    """The simplest counterexample found from `row` (a violating robot of the search), and the
    number of simulations it took: (row, simulations)."""
    base = {k: float(row[k]) for k in COLUMNS}
    used = 0

    def trial(candidates: list[dict]) -> pd.DataFrame:
        nonlocal used
        frame = evaluate_columns(box, {k: np.array([c[k] for c in candidates]) for k in COLUMNS},
                                 first + used, claim, threads=threads)  # fmt: skip
        used += len(candidates)
        return frame

    searched = [n for n in box.names if n in COLUMNS]
    if "radius" in box.names or "bearing" in box.names:
        searched += ["x0", "y0"]  # the start is a column of simulate; round it there
    digits = dict.fromkeys(searched, MAX_DIGITS + 1)

    def rounded(point: dict, which: dict) -> dict:
        return {**point, **{k: round_significant(point[k], d) for k, d in which.items() if d <= MAX_DIGITS}}

    candidates = [rounded(base, dict.fromkeys(searched, k)) for k in range(1, MAX_DIGITS + 1)]
    frame = trial(candidates)
    good = np.flatnonzero(_counts(box, frame, candidates))
    best = base
    if len(good):
        k = int(good[0]) + 1
        digits = dict.fromkeys(searched, k)
        best = candidates[good[0]]
    for name in searched:
        if digits[name] <= 1:
            continue
        tries = [rounded(best, {**digits, name: d}) for d in range(1, min(digits[name], MAX_DIGITS + 1))]
        frame = trial(tries)
        good = np.flatnonzero(_counts(box, frame, tries))
        if len(good):
            digits[name] = int(good[0]) + 1
            best = tries[good[0]]
    out = trial([best]).iloc[0]
    out["digits"] = max((d for d in digits.values() if d <= MAX_DIGITS), default=MAX_DIGITS + 1)
    return out, used


def _counts(box: Box, frame: pd.DataFrame, candidates: list[dict]) -> np.ndarray:
    values = {k: np.array([c[k] for c in candidates]) for k in box.names if k in COLUMNS}
    return frame["violated"].to_numpy(bool) & box.inside(values)
