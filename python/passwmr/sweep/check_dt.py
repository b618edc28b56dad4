"""How sure a sweep is of its step: a random sample of its robots (a team sweep's teams) rerun at dt
and at dt/2, and, per arm, the share whose status, switch count, settling or any claim flag
changes, with the largest change of t_enter. RK4's error falls as dt^4, so what changes from dt to
dt/2 is what dt decides.

The result is written beside the dataset as DIR/dt-check.parquet (a file the store never touches)
and `passwmr summarize` prints it when it is there.
"""

from __future__ import annotations

import math
from dataclasses import replace
from functools import partial
from pathlib import Path

import numpy as np
import pandas as pd

from ..errors import InvalidInputError
from . import sampling
from .bounds import bound_columns
from .dataset import Dataset, _write_parquet
from .team import TeamDataset, calls_of
from .team_sampling import ids_of, teams_of
from .team_spec import arm_name as team_arm_name

FILE = "dt-check.parquet"
# what must not change with the step: the run's outcome, the count, and each claim's flag
FLAGS = ("status", "n_switch", "entered", "settled", "at_most_one_inside", "phi_decreasing", "premise_all")


def sample_ids(n_robots: int, fraction: float, minimum: int, seed: int) -> np.ndarray:
    """`fraction` of the robots (at least `minimum`, at most all), drawn without replacement."""
    k = min(n_robots, max(minimum, math.ceil(fraction * n_robots)))
    return np.sort(np.random.default_rng(seed).choice(n_robots, size=k, replace=False))


def _robot_runs(data: Dataset, ids: np.ndarray, dt: float, threads) -> pd.DataFrame:
    """The summaries and claim flags of robots `ids` run at step dt, one row per robot, by id."""
    from .._simulate import simulate

    spec = data.spec
    arms = np.concatenate([sampling.ids(spec, int(i), int(i) + 1).arm for i in ids])
    frames = []
    for arm in np.unique(arms):
        mine = ids[arms == arm]
        columns = [data.inputs(int(i))[0] for i in mine]
        robots = {k: np.concatenate([np.atleast_1d(c[k]) for c in columns]) for k in columns[0]}
        settings = {**spec.settings(arm), "dt": dt}
        summary = simulate(robots, **settings, log_switches=0, threads=threads).summary
        a = spec.arm_settings[arm]
        flags = bound_columns(
            summary, np.full(len(mine), a.decouple), spec.factor, spec.theta_tol,
            polar=a.controller == "polar", world=spec.world is not None,
        )  # fmt: skip
        head = pd.DataFrame({"id": mine, "arm": arm})
        frames.append(pd.concat([head, summary.reset_index(drop=True), pd.DataFrame(flags)], axis=1))
    return pd.concat(frames, ignore_index=True).sort_values("id", ignore_index=True)


def _team_runs(data: TeamDataset, ids: np.ndarray, dt: float, threads) -> pd.DataFrame:
    """The rows the sweep stores for teams `ids` (summary and claims), run again at step dt, by id:
    the sweep's own calls, so the flags are computed as the dataset's were."""
    spec = data.spec
    at = replace(spec, design=replace(spec.design, dt=dt, log_switches=0))
    where, cols = teams_of(at, ids_of(at, ids))
    frames = [call.rows(call.run(threads))[0] for call in calls_of(at, where, cols)]
    out = pd.concat(frames, ignore_index=True).rename(columns={"team": "id"})
    return out.sort_values("id", ignore_index=True)


def is_team(data) -> bool:
    return isinstance(data, TeamDataset)


def check_dt(data: Dataset | TeamDataset, *, fraction: float = 0.01, minimum: int = 200, seed: int = 0,
             threads: int | None = None) -> pd.DataFrame:  # fmt: skip
    """One row per arm: the sampled robots (teams, in a team sweep), the share that changes any of
    FLAGS (and each flag alone) between dt and dt/2, the largest |t_enter(dt) - t_enter(dt/2)| [s]
    over those in L at both, the median and largest energy drift at dt (robots only; NaN for teams)
    and the share 'inaccurate' at dt."""
    if not 0 < fraction <= 1:
        raise InvalidInputError(f"fraction = {fraction}: must be in (0, 1]")
    spec = data.spec
    if is_team(data):
        runs, count, name = _team_runs, spec.n_teams, partial(team_arm_name, spec)
    else:
        runs, count, name = _robot_runs, spec.n_robots, spec.arm_name
    ids = sample_ids(count, fraction, minimum, seed)
    coarse_all, fine_all = runs(data, ids, spec.dt, threads), runs(data, ids, spec.dt / 2, threads)
    rows = []
    for arm in range(len(spec.arms)):
        coarse = coarse_all[coarse_all["arm"] == arm]
        fine = fine_all[fine_all["arm"] == arm]
        if len(coarse) == 0:
            continue
        changed = {f: (coarse[f].to_numpy() != fine[f].to_numpy()) for f in FLAGS}
        both = np.isfinite(coarse["t_enter"].to_numpy()) & np.isfinite(fine["t_enter"].to_numpy())
        shift = np.abs(coarse["t_enter"].to_numpy() - fine["t_enter"].to_numpy())[both]
        drift = (
            coarse["energy_drift"].to_numpy() if "energy_drift" in coarse else np.full(len(coarse), math.nan)
        )
        rows.append({
            "arm": arm, "arm_name": name(arm), "robots": len(coarse), "dt": spec.dt,
            "changed": float(np.logical_or.reduce(list(changed.values())).mean()),
            **{f"{f}_changed": float(c.mean()) for f, c in changed.items()},
            "t_enter_max_change": float(shift.max()) if shift.size else math.nan,
            "energy_drift_median": float(np.nanmedian(drift)) if np.isfinite(drift).any() else math.nan,
            "energy_drift_max": float(np.nanmax(drift)) if np.isfinite(drift).any() else math.nan,
            "inaccurate": float((coarse["status"] == "inaccurate").mean()),
        })  # fmt: skip
    return pd.DataFrame(rows)


def write(data: Dataset, table: pd.DataFrame) -> Path:
    """The table beside the dataset, written as the store writes its parts (atomically, synced,
    a full disk said in one line)."""
    path = Path(data.root) / FILE
    _write_parquet(path, table, {})
    return path


def read(root: str | Path) -> pd.DataFrame | None:
    path = Path(root) / FILE
    return pd.read_parquet(path) if path.exists() else None


def text(table: pd.DataFrame, noun: str = "robots") -> list[str]:
    """The lines `check-dt` and `summarize` print (`noun`: "teams" for a team sweep)."""
    lines = []
    for row in table.itertuples():
        lines.append(
            f"  {row.arm_name}: {row.robots} {noun} rerun at dt/2 = {row.dt / 2:g} s: "
            f"{100 * row.changed:.1f} % change status, n_switch, settled or a claim "
            f"(n_switch {100 * row.n_switch_changed:.1f} %, settled {100 * row.settled_changed:.1f} %); "
            f"largest t_enter change {row.t_enter_max_change:.3g} s; "
            + (
                f"energy drift median {row.energy_drift_median:.2g}, max {row.energy_drift_max:.2g}; "
                if math.isfinite(row.energy_drift_max)
                else ""
            )
            + f"inaccurate {100 * row.inaccurate:.1f} %"
        )
    return lines
