"""What a sweep found, as text: per arm, how many robots settled, the spread of switch counts and
entry times, and, for the robots to which Theorem 1 applies, how many contradict each of its claims,
with an example robot for each so that it can be rerun (`Dataset.rerun`).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from .bounds import CLAIMS
from .dataset import Dataset

QUANTILES = (0.05, 0.25, 0.5, 0.75, 0.95)


def claims(robots: pd.DataFrame) -> pd.DataFrame:
    """Per group of robots: how many, and for each claim how many violate it and the first robot that does.

    The groups: every robot (Theorem 1 need not apply), the robots whose hypotheses hold
    (hypothesis_ok), those of them whose switches all
    met conditions 1)-2) (premise_all: Theorem 1 applies in full), and those whose switches did
    not (the dwell practice outside the theorem).
    """
    ok = robots["hypothesis_ok"].to_numpy()
    premise = robots["premise_all"].to_numpy()
    groups = {
        "all robots": np.ones(len(robots), dtype=bool),
        "hypotheses hold": ok,
        "and premise_all": ok & premise,
        "but not premise_all": ok & ~premise,
    }
    rows = []
    for group, mask in groups.items():
        sub = robots.loc[mask]
        row = {"group": group, "robots": len(sub)}
        for claim in ("premise_all", *CLAIMS):
            bad = sub.loc[~sub[claim].to_numpy(), "robot"]
            row[claim] = len(bad)
            row[f"{claim}_example"] = int(bad.iloc[0]) if len(bad) else -1
        rows.append(row)
    return pd.DataFrame(rows)


def _quantiles(values: pd.Series, fmt: str) -> str:
    values = values.dropna()
    if values.empty:
        return "none"
    q = np.quantile(values.to_numpy(dtype=float), QUANTILES)
    return "  ".join(format(v, fmt) for v in q) + f"   (max {format(values.max(), fmt)})"


def _count(n: int, total: int) -> str:
    return f"{n:>7d} ({n / total:6.1%})" if total else f"{n:>7d}"


def arm_text(robots: pd.DataFrame) -> list[str]:
    n = len(robots)
    status = robots["status"].value_counts()
    never = int(robots["t_enter"].isna().sum())
    lines = [
        f"  robots {n}: ok {int(status.get('ok', 0))}, diverged {int(status.get('diverged', 0))}",
        f"  entered L                {_count(int(robots['entered'].sum()), n)}",
        f"  settled                  {_count(int(robots['settled'].sum()), n)}"
        "   (in L, sigma = 1, theta at theta1)",
        "  quantiles           " + "  ".join(f"{f'{q:.0%}':>7s}" for q in QUANTILES),
        f"  n_switch            {_quantiles(robots['n_switch'], '7.0f')}",
        f"  t_enter [s]         {_quantiles(robots['t_enter'], '7.2f')}   ({never} never)",
        "  Theorem 1's claims (hypotheses hold: c_m > 0, c_m delta_o >= factor delta_m, decoupled):",
    ]
    for _, row in claims(robots).iterrows():
        total = int(row["robots"])
        lines.append(f"    {row['group']:<24s}{total:>7d} robots")
        for claim, phrase in (("premise_all", "a switch without 1)-2) (premise_all)"), *CLAIMS.items()):
            if not total or (
                row["group"] in ("and premise_all", "but not premise_all") and claim == "premise_all"
            ):
                continue
            bad = int(row[claim])
            example = f"   e.g. robot {int(row[f'{claim}_example'])}" if bad else ""
            lines.append(f"      {phrase:<44s}{_count(bad, total)}{example}")
    return lines


def summarize(data: Dataset) -> str:
    """The text `passwmr summarize DIR` prints."""
    spec, robots = data.spec, data.robots
    incomplete = "" if data.complete else "  (INCOMPLETE: the run has not finished)"
    lines = [
        f"sweep {spec.name}: {len(robots)} of {spec.n_robots} robots{incomplete}",
        f"  dt = {spec.dt:g} s, t_end = {spec.t_end:g} s, method {spec.method}, seed {spec.seed}",
    ]
    if spec.description:
        lines.append(f"  {spec.description}")
    for arm, (supervisor, decouple) in enumerate(spec.arms):
        sub = robots.loc[robots["arm"].to_numpy() == arm]
        lines.append("")
        lines.append(f"arm {arm}: supervisor {supervisor}, decouple {str(decouple).lower()}")
        if sub.empty:
            lines.append("  no robots finished yet")
            continue
        lines.extend(arm_text(sub))
    lines.append("")
    lines.append(
        f"entered L is measured at t_end = {spec.t_end:g} s (the theorem's limit is t -> inf)."
        f" Rerun a robot: passwmr.sweep.load({str(data.root)!r}).rerun(ID)"
    )
    return "\n".join(lines)
