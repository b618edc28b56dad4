"""What a sweep found, as text: per arm, how many robots settled, the spread of switch counts and
entry times, and, for the robots to which Theorem 1 applies, how many contradict each of its claims,
with an example robot for each so that it can be rerun (`Dataset.rerun`).

What the finite horizon makes of a run is said apart from the claims: a robot not yet in L at t_end
is censored (Theorem 1's limit is t -> inf), not a counter-example; a switch count at the dwell's
limit floor(t_end/tau_d) measures the horizon, not the controller; and a dwell tau_d below one step
lets the supervisor switch at every step.

A team sweep (team.py) reads the same per team, with Theorem 1's claims as carried to p_e space in
docs/team.md, and a table by team size (and by spread, when it is a grid axis).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from . import check_dt
from .bounds import CLAIMS
from .dataset import Dataset
from .team import TeamDataset

QUANTILES = (0.05, 0.25, 0.5, 0.75, 0.95)
SATURATED = 0.9  # n_switch at >= 90 % of the most switches the dwell allows in t_end
CENSORED = {"entered": "not in L at t_end"}  # the claim that t_end censors
# Theorem 1's claims as carried to teams (docs/team.md), with the phrase for a violation; kept apart
# from the single robot's CLAIMS so that either list can grow alone.
TEAM_CLAIMS = {
    "entered": "not in L at t_end",
    "at_most_one_inside": "more than one switch inside L",
    "phi_decreasing": "phi_bar_v not decreasing at switches outside L",
}


def claims(robots: pd.DataFrame, id_column: str = "robot", phrases: dict | None = None) -> pd.DataFrame:
    """Per group of robots: how many, and for each claim how many violate it and the first robot that does.

    The groups: every robot (Theorem 1 need not apply), the robots whose hypotheses hold
    (hypothesis_ok), those of them whose switches all
    met conditions 1)-2) (premise_all: Theorem 1 applies in full), and those whose switches did
    not (the dwell practice outside the theorem). For teams, `id_column = "team"` and
    `phrases = TEAM_CLAIMS`.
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
        for claim in ("premise_all", *(CLAIMS if phrases is None else phrases)):
            bad = sub.loc[~sub[claim].to_numpy(), id_column]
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


def _claim_lines(frame: pd.DataFrame, id_column: str, noun: str, phrases: dict, *, premise: bool = True
                 ) -> list[str]:  # fmt: skip
    lines = []
    first = (("premise_all", "a switch without 1)-2) (premise_all)"),) if premise else ()
    for _, row in claims(frame, id_column, phrases).iterrows():
        total = int(row["robots"])
        group = row["group"].replace("robots", noun)
        lines.append(f"    {group:<24s}{total:>7d} {noun}")
        for claim, phrase in (*first, *phrases.items()):
            if not total or (
                row["group"] in ("and premise_all", "but not premise_all") and claim == "premise_all"
            ):
                continue
            bad = int(row[claim])
            example = f"   e.g. {id_column} {int(row[f'{claim}_example'])}" if bad else ""
            lines.append(f"      {phrase:<44s}{_count(bad, total)}{example}")
    return lines


def arm_text(robots: pd.DataFrame, dt: float, t_end: float) -> list[str]:
    n = len(robots)
    status = robots["status"].value_counts()
    never = int(robots["t_enter"].isna().sum())
    lines = [
        f"  robots {n}: ok {int(status.get('ok', 0))}, diverged {int(status.get('diverged', 0))}"
        + (f", collided {int(status['collided'])}" if "collided" in status else ""),
        f"  entered L                {_count(int(robots['entered'].sum()), n)}",
        f"  settled                  {_count(int(robots['settled'].sum()), n)}"
        "   (in L, sigma = 1, theta at theta1)",
        "  quantiles           " + "  ".join(f"{f'{q:.0%}':>7s}" for q in QUANTILES),
        f"  n_switch            {_quantiles(robots['n_switch'], '7.0f')}",
        f"  t_enter [s]         {_quantiles(robots['t_enter'], '7.2f')}   ({never} never)",
        "  Theorem 1's claims (hypotheses hold: c_m > 0, c_m delta_o >= factor delta_m, decoupled):",
    ]
    lines += _claim_lines(robots, "robot", "robots", _violations(CLAIMS))
    return lines + _horizon_lines(robots, "robot", "robots", dt, t_end)


def _violations(phrases: dict) -> dict:
    """The claims a finite run can contradict: all but entering L, which t_end censors."""
    return {k: v for k, v in phrases.items() if k not in CENSORED}


def _horizon_lines(frame: pd.DataFrame, id_column: str, noun: str, dt: float, t_end) -> list[str]:
    """What the finite horizon does: the censored (not yet in L at t_end), the switch counts at the
    dwell's limit, and dwell runs whose tau_d is below one step."""
    lines = [
        "  Not yet in L at t_end (censored by the horizon, not a violation: Theorem 1's limit is t -> inf):",
        *_claim_lines(frame, id_column, noun, CENSORED, premise=False),
    ]
    if "tau_d" not in frame:
        return lines
    t_end = np.asarray(frame["t_end"] if "t_end" in frame else t_end, dtype=float)
    steps = np.floor(t_end / dt + 0.5)
    n_d = np.maximum(np.floor(frame["tau_d"].to_numpy(dtype=float) / dt + 0.5), 1.0)
    limit = np.floor(steps / n_d)  # at most one switch per dwell, the first at step n_d
    supervisor = frame["supervisor"].to_numpy() if "supervisor" in frame else np.full(len(frame), "")
    saturated = (supervisor != "none") & (frame["n_switch"].to_numpy() >= SATURATED * limit) & (limit >= 10)
    short = (supervisor == "dwell") & (frame["tau_d"].to_numpy(dtype=float) < dt)
    for mask, phrase, note in (
        (saturated, "n_switch saturated", f">= {SATURATED:.0%} of floor(t_end/tau_d), the most the dwell "
         "allows: the count measures t_end, not the controller"),
        (short, "dwell with tau_d below one step", f"tau_d < dt = {dt:g} s: it may switch at every step"),
    ):  # fmt: skip
        if not mask.any() and phrase != "n_switch saturated":
            continue
        example = f"   e.g. {id_column} {int(frame.loc[mask, id_column].iloc[0])}" if mask.any() else ""
        lines.append(f"  {phrase:<48s}{_count(int(mask.sum()), len(frame))}{example}")
        lines.append(f"    ({note})")
    return lines


def _by(teams: pd.DataFrame, column: str, label: str, short: str) -> list[str]:
    """One line per value of `column`: teams, entered, settled, median switches, t_enter quantiles."""
    lines = [
        f"  {'by ' + label:<20s}teams  entered  settled  n_switch 50%  t_enter 50%    95%  never  t_end [s]"
    ]
    for value, sub in teams.groupby(column, sort=True):
        t = sub["t_enter"].dropna().to_numpy()
        t50, t95 = (f"{np.quantile(t, 0.5):.2f}", f"{np.quantile(t, 0.95):.2f}") if len(t) else ("-", "-")
        lo, hi = sub["t_end"].min(), sub["t_end"].max()
        horizon = f"{lo:.4g}" if lo == hi else f"{lo:.4g}-{hi:.4g}"
        lines.append(
            f"    {f'{short} = {value:g}':<16s}{len(sub):>7d}  {sub['entered'].mean():7.1%}"
            f"  {sub['settled'].mean():7.1%}  {sub['n_switch'].median():12.0f}  {t50:>11s} {t95:>6s}"
            f"  {int(np.isnan(sub['t_enter'].to_numpy()).sum()):5d}  {horizon:>9s}"
        )
    return lines


def team_arm_text(teams: pd.DataFrame, dt: float, t_end: float, *, by_spread: bool = False) -> list[str]:
    n = len(teams)
    status = teams["status"].value_counts()
    never = int(teams["t_enter"].isna().sum())
    lines = [
        f"  teams {n} ({int(teams['n'].sum())} robots): ok {int(status.get('ok', 0))},"
        f" diverged {int(status.get('diverged', 0))}",
        f"  entered L                {_count(int(teams['entered'].sum()), n)}",
        f"  settled                  {_count(int(teams['settled'].sum()), n)}"
        "   (in L, sigma = 1, every heading at theta1)",
        "  quantiles           " + "  ".join(f"{f'{q:.0%}':>7s}" for q in QUANTILES),
        f"  n_switch            {_quantiles(teams['n_switch'], '7.0f')}",
        f"  t_enter [s]         {_quantiles(teams['t_enter'], '7.2f')}   ({never} never)",
        *_by(teams, "n", "team size", "n"),
    ]
    if by_spread:
        lines += _by(teams, "spread", "spread [m]", "spread")
    lines.append(
        "  Theorem 1's claims in p_e space (hypotheses hold: c_m > 0, c_m delta_o >= factor delta_m,"
        " decoupled):"
    )
    lines += _claim_lines(teams, "team", "teams", _violations(TEAM_CLAIMS))
    return lines + _horizon_lines(teams, "team", "teams", dt, t_end)


def _dt_check_lines(root, noun: str) -> list[str]:
    """The dt check's lines, when `passwmr check-dt` has written one beside the dataset."""
    checked = check_dt.read(root)
    if checked is None:
        return []
    return ["", "dt check (passwmr check-dt):", *check_dt.text(checked, noun)]


def summarize_teams(data: TeamDataset) -> str:
    """The text `passwmr summarize DIR` prints for a team sweep."""
    from .distributions import Grid

    spec, teams = data.spec, data.teams
    incomplete = "" if data.complete else "  (INCOMPLETE: the run has not finished)"
    horizon = f"{spec.t_end:g} s" + (f" x (n/2)^{spec.t_end_power:g}" if spec.t_end_power else "")
    lines = [
        f"team sweep {spec.name}: {len(teams)} of {spec.n_teams} teams{incomplete}",
        f"  dt = {spec.dt:g} s, t_end = {horizon}, method {spec.method}, seed {spec.seed}",
    ]
    if spec.description:
        lines.append(f"  {spec.description}")
    for arm, (graph, supervisor, decouple) in enumerate(spec.arms):
        sub = teams.loc[teams["arm"].to_numpy() == arm]
        lines.append("")
        lines.append(f"arm {arm}: graph {graph}, supervisor {supervisor}, decouple {str(decouple).lower()}")
        if sub.empty:
            lines.append("  no teams finished yet")
            continue
        lines.extend(team_arm_text(sub, spec.dt, spec.t_end, by_spread=isinstance(spec.spread, Grid)))
    lines.extend(_dt_check_lines(data.root, "teams"))
    lines.append("")
    lines.append(
        "entered L is measured at t_end (the theorem's limit is t -> inf)."
        f" Rerun a team: passwmr.sweep.load({str(data.root)!r}).rerun(ID)"
    )
    return "\n".join(lines)


def summarize(data: Dataset | TeamDataset) -> str:
    """The text `passwmr summarize DIR` prints."""
    if isinstance(data, TeamDataset):
        return summarize_teams(data)
    spec, robots = data.spec, data.robots
    incomplete = "" if data.complete else "  (INCOMPLETE: the run has not finished)"
    lines = [
        f"sweep {spec.name}: {len(robots)} of {spec.n_robots} robots{incomplete}",
        f"  dt = {spec.dt:g} s, t_end = {spec.t_end:g} s, method {spec.method}, seed {spec.seed}",
    ]
    if spec.description:
        lines.append(f"  {spec.description}")
    for arm in range(len(spec.arms)):
        sub = robots.loc[robots["arm"].to_numpy() == arm]
        lines.append("")
        lines.append(f"arm {arm}: {spec.arm_name(arm)}")
        if sub.empty:
            lines.append("  no robots finished yet")
            continue
        lines.extend(arm_text(sub, spec.dt, spec.t_end))
    lines.extend(_dt_check_lines(data.root, "robots"))
    lines.append("")
    lines.append(
        f"entered L is measured at t_end = {spec.t_end:g} s (the theorem's limit is t -> inf)."
        f" Rerun a robot: passwmr.sweep.load({str(data.root)!r}).rerun(ID)"
    )
    return "\n".join(lines)
