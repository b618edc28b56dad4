"""One batch of candidate robots through passwmr.simulate: their summary, hypotheses, margins and
the objective the search minimizes."""

from __future__ import annotations

import numpy as np
import pandas as pd

from .._robots import COLUMNS, DEFAULTS
from .._simulate import simulate
from ..errors import InvalidInputError
from ..sweep.bounds import bound_columns
from ..sweep.spec import POSITION
from .box import Box
from .margins import CLAIMS, MARGINS, margins, violated

LOG_SWITCHES = 4096  # every switch of a run must be logged for its margins (the summary checks it)

# The objective: tanh of the claim's margin (in (-1, 1); the ranks are the margin's), and above it
# the robots that cannot count: a run that is not "ok", a robot outside the hypotheses (pushed back
# by how far it misses them), a robot the core refused.
NOT_OK, NO_HYPOTHESIS, REFUSED = 1.5, 2.0, 4.0


def evaluate(box: Box, u: np.ndarray, first: int, claim: str, *, threads: int | None = None) -> pd.DataFrame:
    """The robots at unit points u, simulation indices first, first + 1, ...: one row each with
    every input column, the outcome, hypothesis_ok, the margins, `counted` (hypothesis-holding and
    "ok": the robots a claim is judged on), `violated` (a counted robot for which `claim` fails: a
    counterexample) and `objective`."""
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
    columns = {"simulation": np.arange(first, first + n)}
    for k in COLUMNS:  # every input of simulate, the defaults written out
        columns[k] = np.broadcast_to(np.asarray(inputs.get(k, DEFAULTS.get(k, np.nan)), float), (n,))
    columns["refused"] = refused.astype(str)
    outcome = {
        "status": np.full(n, "refused", dtype=object), "n_switch": np.zeros(n, np.int64),
        "n_switch_inside": np.zeros(n, np.int64), "t_enter": np.full(n, np.nan),
        "c_m_used": np.full(n, np.nan), "hypothesis_ok": np.zeros(n, bool),
        "hypothesis_slack": np.full(n, np.nan),
        **{c: np.full(n, np.nan) for c in MARGINS}, **{f"fails_{c}": np.zeros(n, bool) for c in CLAIMS},
    }  # fmt: skip
    if len(keep):
        summary = result.summary.reset_index(drop=True)
        # the core's margins; from the switch log where a core predates them
        m = summary if MARGINS[0] in summary else margins(summary, result.switches)
        bounds = bound_columns(summary, np.full(len(keep), settings["decouple"]), box.spec.factor,
                               box.spec.theta_tol, world=box.spec.world is not None)  # fmt: skip
        got = {
            "status": summary["status"].to_numpy(), "n_switch": summary["n_switch"].to_numpy(),
            "n_switch_inside": summary["n_switch_inside"].to_numpy(),
            "t_enter": summary["t_enter"].to_numpy(),
            "c_m_used": summary["c_m"].to_numpy(), "hypothesis_ok": bounds["hypothesis_ok"],
            "hypothesis_slack": _hypothesis_slack(summary, box),
            **{c: m[c].to_numpy() for c in MARGINS}, **{f"fails_{c}": violated(c, summary) for c in CLAIMS},
        }  # fmt: skip
        for k, v in got.items():
            outcome[k][keep] = v
    return _objective(pd.DataFrame({**columns, **outcome}), claim)


def _hypothesis_slack(summary: pd.DataFrame, box: Box) -> np.ndarray:
    """c_m delta_o / (factor delta_m) - 1: >= 0 where the paper's c_m delta_o >> delta_m holds."""
    with np.errstate(invalid="ignore", divide="ignore"):
        return (
            summary["c_m"].to_numpy()
            * summary["delta_o"].to_numpy()
            / (box.spec.factor * summary["delta_m"].to_numpy())
            - 1.0
        )


def _objective(frame: pd.DataFrame, claim: str) -> pd.DataFrame:
    margin = frame[CLAIMS[claim]].to_numpy(float)
    status = frame["status"].to_numpy()
    ok = frame["hypothesis_ok"].to_numpy(bool)
    slack = frame["hypothesis_slack"].to_numpy(float)
    fails = frame[f"fails_{claim}"].to_numpy(bool)
    with np.errstate(invalid="ignore"):
        objective = np.where(np.isnan(margin), 1.0, np.tanh(margin))
        objective = np.where(status != "ok", NOT_OK, objective)
        objective = np.where(ok, objective, NO_HYPOTHESIS + np.tanh(np.nan_to_num(-slack, nan=1.0).clip(0)))
        objective = np.where(status == "refused", REFUSED, objective)
    frame["counted"] = ok & (status == "ok")  # the robots a claim is judged on
    frame["violated"] = frame["counted"] & fails
    frame["objective"] = objective
    return frame
