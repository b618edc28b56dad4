"""The falsification study (sweeps/falsification/README.md): random sampling's failure rate on each
box, then the falsification rate and simulations to the first counterexample over 10 seeds at
budgets 1,000 and 10,000, CMA-ES against random sampling of the same box.

    python sweeps/falsification/study.py rate  BOX [--robots 100000]   # -> rate-BOX.json
    python sweeps/falsification/study.py table BOX [--seeds 10]        # -> table-BOX.parquet
    python sweeps/falsification/study.py report                        # the README's table, as text
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import pandas as pd

from passwmr.falsify import CLAIMS, falsify

HERE = Path(__file__).parent
BUDGETS = (1000, 10000)
METHODS = ("cma-es", "random")


def rate(box: str, robots: int, claim: str) -> dict:
    r = falsify(HERE / f"{box}.toml", claim=claim, budget=robots, seed=0, method="random", all=True,
                shrink_first=False)  # fmt: skip
    s = r.search
    counted = s["hypothesis_ok"] & (s["status"] == "ok")
    out = {
        "box": box, "robots": len(s), "counted": int(counted.sum()),
        "status": {k: int(v) for k, v in s["status"].value_counts().items()},
        "seconds": round(r.seconds, 1),
        "fails": {c: int((counted & s[f"fails_{c}"].fillna(False).astype(bool)).sum()) for c in CLAIMS},
    }  # fmt: skip
    s.loc[counted & s[f"fails_{claim}"].fillna(False).astype(bool)].to_parquet(
        HERE / f"rate-{box}-fails.parquet"
    )
    (HERE / f"rate-{box}.json").write_text(json.dumps(out, indent=1) + "\n")
    return out


def table(box: str, seeds: int, claim: str) -> pd.DataFrame:
    rows = []
    for method in METHODS:
        for budget in BUDGETS if method == "cma-es" else BUDGETS[-1:]:
            for seed in range(seeds):
                r = falsify(HERE / f"{box}.toml", claim=claim, budget=budget, seed=seed, method=method,
                            shrink_first=False)  # fmt: skip
                best = r.search.groupby("simulation")["objective"].min().cummin()
                rows.append({"box": box, "method": method, "budget": budget, "seed": seed, "first": r.first,
                             "simulations": r.simulations, "seconds": r.seconds,
                             "best": best.to_numpy()})  # fmt: skip
                print(box, method, budget, seed, r.first, f"{r.seconds:.1f} s", flush=True)
    frame = pd.DataFrame(rows)
    frame.to_parquet(HERE / f"table-{box}.parquet")
    return frame


def report() -> str:
    head = "| box | random failure rate | method | budget | found (of 10 seeds) | median sims to the first |"
    lines = [head, "|---|---:|---|---:|---:|---:|"]
    for path in sorted(HERE.glob("table-*.parquet")):
        t = pd.read_parquet(path)
        box = t["box"].iloc[0]
        info = json.loads((HERE / f"rate-{box}.json").read_text())
        fails = info["fails"]["phi_decreasing"]
        rate_text = f"{fails} / {info['counted']:,} = {fails / info['counted']:.1e}"
        for method in METHODS:
            for budget in BUDGETS:
                sub = (
                    t[t["method"] == method]
                    if method == "random"
                    else t[(t["method"] == method) & (t["budget"] == budget)]
                )
                # random: the first `budget` points of a 10,000 run are the run of that budget
                first = sub["first"].where(sub["first"] <= budget)
                found = int(first.notna().sum())
                # the median over every seed, a seed without a find counting as more than the budget
                med = np.median(first.fillna(np.inf).to_numpy(float))
                shown = f"{med:,.0f}" if np.isfinite(med) else f"> {budget:,}"
                lines.append(
                    f"| {box} | {rate_text} | {method} | {budget:,} | {found} / {len(sub)} | {shown} |"
                )
    return "\n".join(lines)


if __name__ == "__main__":
    p = argparse.ArgumentParser()
    p.add_argument("what", choices=["rate", "table", "report"])
    p.add_argument("box", nargs="?")
    p.add_argument("--robots", type=int, default=100_000)
    p.add_argument("--seeds", type=int, default=10)
    p.add_argument("--claim", default="phi_decreasing")
    a = p.parse_args()
    if a.what == "rate":
        print(rate(a.box, a.robots, a.claim))
    elif a.what == "table":
        table(a.box, a.seeds, a.claim)
    else:
        print(report())
