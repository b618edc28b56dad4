"""One batch of candidate robots through passwmr.simulate: their summary, hypotheses, margins and
the objective the search minimizes."""

from __future__ import annotations

import numpy as np
import pandas as pd

from .._robots import COLUMNS
from .._simulate import simulate
from ..errors import InvalidInputError
from ..sweep.bounds import bound_columns
from ..sweep.spec import POSITION
from .box import Box
from .margins import CLAIMS, margins, violated

LOG_SWITCHES = 4096  # every switch of a run must be logged for its margins (the summary checks it)

# The objective: tanh of the claim's margin (in (-1, 1); the ranks are the margin's), and above it
# the robots that cannot count: a run that is not "ok", a robot outside the hypotheses (pushed back
# by how far it misses them), a robot the core refused.
NOT_OK, NO_HYPOTHESIS, REFUSED = 1.5, 2.0, 4.0


def evaluate(box: Box, u: np.ndarray, first: int, claim: str, *, threads: int | None = None) -> pd.DataFrame:
    """The robots at unit points u, simulation indices first, first + 1, ...: one row each with
    every input column, the outcome, hypothesis_ok, the margins, `violated` (a counterexample to
    `claim`: it fails for a hypothesis-holding robot whose run is "ok") and `objective`."""
    cols = box.columns(u, first)
    return evaluate_columns(box, {k: v for k, v in cols.items() if k not in POSITION}, first, claim,
                            threads=threads)  # fmt: skip


def evaluate_columns(box: Box, inputs: dict, first: int, claim: str, *, threads: int | None = None):
    """As `evaluate`, for robots given by their simulate() columns."""
    n = len(next(iter(inputs.values())))
    keep = np.arange(n)
    refused = np.full(n, "", dtype=object)
    settings = box.settings()
    while len(keep):
        try:
            result = simulate({k: v[keep] for k, v in inputs.items()}, **settings,
                              log_switches=LOG_SWITCHES, threads=threads)  # fmt: skip
            break
        except InvalidInputError as exc:  # one robot the core refuses (e.g. no bound (15) > 0)
            if exc.row is None:
                raise
            refused[keep[exc.row]] = str(exc)
            keep = np.delete(keep, exc.row)
    frame = pd.DataFrame({"simulation": np.arange(first, first + n)})
    for k in COLUMNS:
        frame[k] = inputs[k] if k in inputs else np.nan
    frame = _fill_defaults(frame, inputs)
    frame["refused"] = refused.astype(str)
    if len(keep) == 0:
        return _empty_outcome(frame, claim)
    summary = result.summary.reset_index(drop=True)
    m = margins(summary, result.switches)
    bounds = bound_columns(summary, np.full(len(keep), settings["decouple"]), box.spec.factor,
                           box.spec.theta_tol, world=box.spec.world is not None)  # fmt: skip
    outcome = pd.DataFrame({
        "status": summary["status"].to_numpy(), "n_switch": summary["n_switch"].to_numpy(),
        "n_switch_inside": summary["n_switch_inside"].to_numpy(), "t_enter": summary["t_enter"].to_numpy(),
        "c_m_used": summary["c_m"].to_numpy(), "hypothesis_ok": bounds["hypothesis_ok"],
        "hypothesis_slack": _hypothesis_slack(summary, box),
        **{c: m[c].to_numpy() for c in m.columns},
        **{f"fails_{c}": violated(c, summary) for c in CLAIMS},
    })  # fmt: skip
    outcome.index = keep
    frame = frame.join(outcome)
    return _objective(frame, claim)


def _fill_defaults(frame: pd.DataFrame, inputs: dict) -> pd.DataFrame:
    from .._robots import DEFAULTS

    for k, v in DEFAULTS.items():
        if k not in inputs:
            frame[k] = v
    return frame


def _hypothesis_slack(summary: pd.DataFrame, box: Box) -> np.ndarray:
    """c_m delta_o / (factor delta_m) - 1: >= 0 where the paper's c_m delta_o >> delta_m holds."""
    with np.errstate(invalid="ignore", divide="ignore"):
        return (
            summary["c_m"].to_numpy()
            * summary["delta_o"].to_numpy()
            / (box.spec.factor * summary["delta_m"].to_numpy())
            - 1.0
        )


def _empty_outcome(frame: pd.DataFrame, claim: str) -> pd.DataFrame:
    frame["status"] = "refused"
    frame["hypothesis_ok"] = False
    return _objective(frame, claim)


def _objective(frame: pd.DataFrame, claim: str) -> pd.DataFrame:
    margin = frame[CLAIMS[claim]].to_numpy(float) if CLAIMS[claim] in frame else np.full(len(frame), np.nan)
    status = frame["status"].fillna("refused").to_numpy()
    ok = frame["hypothesis_ok"].fillna(False).to_numpy(bool)
    slack = frame.get("hypothesis_slack", pd.Series(np.nan, index=frame.index)).to_numpy(float)
    fails = frame.get(f"fails_{claim}", pd.Series(False, index=frame.index)).fillna(False).to_numpy(bool)
    with np.errstate(invalid="ignore"):
        objective = np.where(np.isnan(margin), 1.0, np.tanh(margin))
        objective = np.where(status != "ok", NOT_OK, objective)
        objective = np.where(ok, objective, NO_HYPOTHESIS + np.tanh(np.nan_to_num(-slack, nan=1.0).clip(0)))
        objective = np.where(status == "refused", REFUSED, objective)
    frame["status"] = status
    frame["hypothesis_ok"] = ok
    frame["violated"] = ok & (status == "ok") & fails
    frame["objective"] = objective
    return frame
