"""How a Result or TeamResult shows itself: a one-line `repr` and a small HTML card for notebooks
(counts, status, Theorem 1's claims at a glance, then the first rows of the summary)."""

from __future__ import annotations

import html

import numpy as np
import pandas as pd

_HEAD = 5  # rows of the summary shown under the card


def facts(summary: pd.DataFrame, noun: str) -> list[tuple[str, str]]:
    """(label, value) pairs: the numbers a reader looks for first."""
    n = len(summary)
    if n == 0:
        return [(noun, "0")]
    status = summary["status"].value_counts()
    entered = summary["t_enter"].notna()
    switches = summary["n_switch"].to_numpy()
    one = n == 1
    rows = [
        (noun[:-1] if one else noun, f"{n}"),
        ("status", ", ".join(f"{k} {int(v)}" for k, v in status.items())),
        ("in L at t_end", _share(int(entered.sum()), n)),
        ("n_switch", f"{switches[0]}" if one else f"median {np.median(switches):g}, max {switches.max()}"),
    ]
    if entered.any():
        t = summary.loc[entered, "t_enter"].median()
        rows.append(("t_enter [s]", f"{t:.3g}" if one else f"median {t:.3g}"))
    for claim, label in (("premise_all", "every switch met 1)-2)"), ("phi_decreasing", "phi decreasing")):
        rows.append((label, _share(int(summary[claim].sum()), n)))
    inside = int((summary["n_switch_inside"] <= 1).sum())
    rows.append(("<= 1 switch inside L", _share(inside, n)))
    return rows


def _share(k: int, n: int) -> str:
    return f"{k} of {n} ({k / n:.1%})" if n > 1 else ("yes" if k else "no")


def _tables(result) -> list[tuple[str, pd.DataFrame | None]]:
    names = ("switches", "robots", "trajectory", "team_trajectory")
    return [(name, getattr(result, name)) for name in names if hasattr(result, name)]


def _shape(frame: pd.DataFrame | None) -> str:
    return "none (record_every=None)" if frame is None else f"{len(frame)} rows"


def text(result, kind: str, noun: str) -> str:
    """`Result(3 robots: ok 3; in L at t_end 2 of 3 (66.7%); n_switch median 4, max 7; ...)`."""
    (name, n), *rest = facts(result.summary, noun)
    parts = [f"{n} {name}", *(f"{label} {value}" for label, value in rest)]
    tables = ", ".join(f"{name}: {_shape(frame)}" for name, frame in _tables(result))
    return f"{kind}({'; '.join(parts)} | {tables})"


def card(result, kind: str, noun: str) -> str:
    """The HTML of a notebook's display: the facts, the tables' sizes, and the summary's first rows."""
    cell = "style='text-align:left'"
    rows = "".join(
        f"<tr><th {cell}>{html.escape(k)}</th><td {cell}>{html.escape(v)}</td></tr>"
        for k, v in facts(result.summary, noun) + [(name, _shape(f)) for name, f in _tables(result)]
    )
    head = result.summary.head(_HEAD).to_html(max_cols=14, border=0)
    more = len(result.summary) - _HEAD
    tail = f"<p>... {more} more {noun}; the whole table is <code>.summary</code></p>" if more > 0 else ""
    return (
        f"<div><strong>passwmr.{kind}</strong><table>{rows}</table>"
        f"<details><summary>summary (first {min(_HEAD, len(result.summary))} rows)</summary>{head}{tail}"
        "</details></div>"
    )
