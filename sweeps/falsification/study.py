"""The falsification study (sweeps/falsification/README.md): random sampling's failure rate on each
box under the theorem supervisor and, on the same robots, what the strict supervisor costs; then the
falsification rate and simulations to the first counterexample over 10 seeds at budgets 1,000 and
10,000 against random sampling of the same box; and the strict supervisor's audit by the search at
10x the budget.

A box is a spec of this folder (box-a, box-b), run with its located switches (switching = "event",
the default) or, with the suffix "-grid", on the step grid (the sampled-data supervisor):

    python sweeps/falsification/study.py sample BOX [--robots 100000]   # -> rate-BOX.json, cost-BOX.json
    python sweeps/falsification/study.py table  BOX [--seeds 10] [--methods M ...]  # -> table-BOX.parquet
    python sweeps/falsification/study.py audit  BOX [--seeds 10]        # -> audit-BOX.parquet
    python sweeps/falsification/study.py dtcheck                        # -> dtcheck.parquet
    python sweeps/falsification/study.py conditional BOX [--robots 1000] # -> conditional-BOX.parquet
    python sweeps/falsification/study.py report                         # the README's tables, as text
    python sweeps/falsification/study.py figure                         # -> convergence.png, landscape.png
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import pandas as pd
import tomllib

from passwmr.falsify import CLAIMS, falsify

HERE = Path(__file__).parent
BUDGETS = (1000, 10000)
# the best search first (the audit's), its predecessors, the baseline
METHODS = ("subset", "lines", "cma-es", "random")
AUDIT_BUDGET = 10 * BUDGETS[0]


def spec(box: str, supervisor: str = "theorem") -> dict:
    """The spec of BOX ("box-a", "box-b-grid", ...) with the supervisor given."""
    name, grid = box.removesuffix("-grid"), box.endswith("-grid")
    d = tomllib.loads((HERE / f"{name}.toml").read_text())
    d["sweep"]["switching"] = "grid" if grid else "event"
    d["sweep"]["supervisor"] = supervisor
    return d


def _fails(s: pd.DataFrame, claim: str) -> pd.Series:
    return s["counted"] & s[f"fails_{claim}"].fillna(False).astype(bool)


def sample(box: str, robots: int, claim: str, supervisors=("theorem", "strict")) -> dict:
    """Random sampling's failure rate under "theorem" and, on the same robots, "strict"'s; with
    `supervisors` one of them, the stored record of the other is kept."""
    runs = {}
    for supervisor in supervisors:
        r = falsify(spec(box, supervisor), claim=claim, budget=robots, seed=0, method="random", all=True,
                    shrink_first=False)  # fmt: skip
        runs[supervisor] = r
    cost_path = HERE / f"cost-{box}.json"
    cost = json.loads(cost_path.read_text()) if cost_path.exists() else {"box": box, "robots": robots}
    for supervisor, r in runs.items():
        t = r.search
        c = t["counted"]
        settled = c & (t["margin_entered"] >= 0)
        cost[supervisor] = {
            "counted": int(c.sum()), "settled": int(settled.sum()),
            "median_t_enter": float(np.median(t.loc[settled, "t_enter"])),
            "mean_n_switch": float(t.loc[c, "n_switch"].mean()),
            "median_n_switch": float(t.loc[c, "n_switch"].median()),
            "fails": {k: int(_fails(t, k).sum()) for k in CLAIMS},
            "seconds": round(r.seconds, 1),
        }  # fmt: skip
    cost_path.write_text(json.dumps(cost, indent=1) + "\n")
    if "theorem" not in runs:
        return {"cost": cost}
    s = runs["theorem"].search
    counted = s["counted"]
    rate = {
        "box": box, "robots": len(s), "counted": int(counted.sum()),
        "status": {k: int(v) for k, v in s["status"].value_counts().items()},
        "seconds": round(runs["theorem"].seconds, 1),
        "fails": {c: int(_fails(s, c).sum()) for c in CLAIMS},
    }  # fmt: skip
    s.loc[_fails(s, claim)].to_parquet(HERE / f"rate-{box}-fails.parquet")
    (HERE / f"rate-{box}.json").write_text(json.dumps(rate, indent=1) + "\n")
    return {"rate": rate, "cost": cost}


def _best(r) -> np.ndarray:
    return r.search.groupby("simulation")["objective"].min().cummin().to_numpy()


def table(box: str, seeds: int, claim: str, methods=METHODS) -> pd.DataFrame:
    """The searches of `methods` over the seeds; a stored table keeps its rows of other methods."""
    rows = []
    for method in methods:
        for budget in BUDGETS if method != "random" else BUDGETS[-1:]:
            for seed in range(seeds):
                r = falsify(
                    spec(box), claim=claim, budget=budget, seed=seed, method=method, shrink_first=False
                )
                rows.append({"box": box, "method": method, "budget": budget, "seed": seed,
                             "first": r.first, "simulations": r.simulations, "seconds": r.seconds,
                             "best": _best(r)})  # fmt: skip
                print(box, method, budget, seed, r.first, f"{r.seconds:.1f} s", flush=True)
    frame = pd.DataFrame(rows)
    path = HERE / f"table-{box}.parquet"
    if path.exists():
        kept = pd.read_parquet(path)
        frame = pd.concat([kept[~kept["method"].isin(methods)], frame], ignore_index=True)
    frame.to_parquet(path)
    return frame


def audit(box: str, seeds: int) -> pd.DataFrame:
    """The search against "strict", every claim it guarantees, at 10x the budget, to the end."""
    rows = []
    for claim in ("phi_decreasing", "at_most_one_inside"):
        for seed in range(seeds):
            r = falsify(spec(box, "strict"), claim=claim, budget=AUDIT_BUDGET, seed=seed, method=METHODS[0],
                        all=True, shrink_first=False)  # fmt: skip
            s = r.search
            least = s[CLAIMS[claim]].where(s["counted"]).min()
            rows.append({"box": box, "claim": claim, "seed": seed, "simulations": r.simulations,
                         "counterexamples": len(r.counterexamples), "least_margin": float(least),
                         "seconds": r.seconds})  # fmt: skip
            print(box, claim, seed, len(r.counterexamples), f"{least:.3g}", f"{r.seconds:.1f} s", flush=True)
    frame = pd.DataFrame(rows)
    frame.to_parquet(HERE / f"audit-{box}.parquet")
    return frame


DT_DIVISORS = (1, 2, 4)  # the counterexamples rerun at dt, dt/2, dt/4 (issue 12's dt check)


def dtcheck() -> pd.DataFrame:
    """Every stored counterexample of the samples (rate-BOX-fails.parquet) simulated again at dt / n
    for n in DT_DIVISORS, with its box's switching: does it still break phi_decreasing, by how much?"""
    import passwmr
    from passwmr._robots import COLUMNS
    from passwmr.falsify.box import box as box_of
    from passwmr.sweep.spec import parse

    rows = []
    for path in sorted(HERE.glob("rate-*-fails.parquet")):
        name = path.name.removeprefix("rate-").removesuffix("-fails.parquet")
        fails = pd.read_parquet(path)
        settings = box_of(parse(spec(name))).settings()
        for n in DT_DIVISORS:
            inputs = {k: fails[k].to_numpy() for k in COLUMNS}
            r = passwmr.simulate(inputs, **{**settings, "dt": settings["dt"] / n}, log_switches=4096)
            s = r.summary.reset_index(drop=True)
            for j, sim in enumerate(fails["simulation"]):
                rows.append({"box": name, "simulation": int(sim), "dt": settings["dt"] / n, "divisor": n,
                             "status": s["status"].iloc[j],
                             "phi_decreasing": bool(s["phi_decreasing"].iloc[j]),
                             "margin": float(s["margin_phi_decreasing"].iloc[j]),
                             "n_switch": int(s["n_switch"].iloc[j])})  # fmt: skip
            print(name, n, int((~s["phi_decreasing"]).sum()), "of", len(s), flush=True)
    frame = pd.DataFrame(rows)
    frame.to_parquet(HERE / "dtcheck.parquet")
    return frame


def conditional(box: str, robots: int, claim: str) -> pd.DataFrame:
    """For every stored counterexample of BOX's sample (rate-BOX-fails.parquet): its parameters held
    and `robots` starts drawn from the box, then its start held and `robots` parameter sets drawn;
    the share of each batch that breaks `claim` (a hypothesis-holding, "ok" run). Which of the two
    does a failure hinge on?"""
    from passwmr.falsify.box import box as box_of
    from passwmr.falsify.evaluate import evaluate_columns
    from passwmr.sweep.spec import POSITION, parse

    b = box_of(parse(spec(box)))
    fails = pd.read_parquet(HERE / f"rate-{box}-fails.parquet")
    start = ("x0", "y0", "theta0")
    rng = np.random.default_rng(7)
    rows = []
    for _, fail in fails.iterrows():
        row = {"box": box, "simulation": int(fail["simulation"])}
        for held, keys in (("parameters", [k for k in b.spec.params if k in fail]), ("start", start)):
            cols = b.columns(rng.uniform(0.0, 1.0, (robots, b.dim)), 0)
            cols = {k: v for k, v in cols.items() if k not in POSITION}
            cols.update({k: np.full(robots, float(fail[k])) for k in keys})
            r = evaluate_columns(b, cols, 0, claim)
            row[f"rate_{held}_held"] = float(r["violated"].mean())
        rows.append(row)
        print(row, flush=True)
    frame = pd.DataFrame(rows).assign(robots=robots)
    frame.to_parquet(HERE / f"conditional-{box}.parquet")
    return frame


def _conditional_lines() -> list[str]:
    paths = sorted(HERE.glob("conditional-*.parquet"))
    if not paths:
        return []
    lines = ["", "| box | counterexamples | robots each | parameters held, start drawn: min / median / max |"
             " start held, parameters drawn: min / median / max |", "|---|---:|---:|---|---|"]  # fmt: skip
    for path in paths:
        c = pd.read_parquet(path)
        p, s = c["rate_parameters_held"], c["rate_start_held"]
        lines.append(f"| {c['box'].iloc[0]} | {len(c)} | {int(c['robots'].iloc[0]):,} |"
                     f" {p.min():.3f} / {p.median():.3f} / {p.max():.3f} |"
                     f" {s.min():.3f} / {s.median():.3f} / {s.max():.3f} |")  # fmt: skip
    return lines


def _dtcheck_lines() -> list[str]:
    path = HERE / "dtcheck.parquet"
    if not path.exists():
        return []
    t = pd.read_parquet(path)
    lines = ["", "| box | dt [s] | counterexamples rerun | still phi_v not decreasing | \"ok\" |"
             " margin: min / median / max |", "|---|---:|---:|---:|---:|---|"]  # fmt: skip
    for (box, _), g in t.groupby(["box", "divisor"], sort=True):
        still = g[(g["status"] == "ok") & ~g["phi_decreasing"]]
        m = g["margin"]
        lines.append(
            f"| {box} | {g['dt'].iloc[0]:.2e} | {len(g)} | {len(still)} | {(g['status'] == 'ok').sum()} |"
            f" {m.min():+.4f} / {m.median():+.4f} / {m.max():+.4f} |"
        )
    return lines


def _rate_text(box: str) -> str:
    info = json.loads((HERE / f"rate-{box}.json").read_text())
    fails = info["fails"]["phi_decreasing"]
    return f"{fails} / {info['counted']:,} = {fails / info['counted']:.1e}"


def report() -> str:
    lines = ["| box | robots drawn | hypothesis-holding, \"ok\" | phi_v not decreasing | rate |"
             " more than one switch inside L | a switch without 1)-2) | (13) broken |",
             "|---|---:|---:|---:|---:|---:|---:|---:|"]  # fmt: skip
    for path in sorted(HERE.glob("rate-*.json")):
        info = json.loads(path.read_text())
        f = info["fails"]
        lines.append(
            f"| {info['box']} | {info['robots']:,} | {info['counted']:,} | {f['phi_decreasing']} |"
            f" {f['phi_decreasing'] / info['counted']:.1e} | {f['at_most_one_inside']} | {f['premise_all']} |"
            f" {f['ratio_min_over_c_m']} |"
        )
    head = "| box | random failure rate | method | budget | found (of 10 seeds) | median sims to the first |"
    lines += ["", head, "|---|---:|---|---:|---:|---:|"]
    for path in sorted(HERE.glob("table-*.parquet")):
        t = pd.read_parquet(path)
        box = t["box"].iloc[0]
        for method in (m for m in METHODS if m in set(t["method"])):
            for budget in BUDGETS:
                sub = t[
                    (t["method"] == method) & (t["budget"] == (budget if method != "random" else BUDGETS[-1]))
                ]
                # random: the first `budget` points of a 10,000 run are the run of that budget
                first = sub["first"].where(sub["first"] <= budget)
                found = int(first.notna().sum())
                # the median over every seed, a seed without a find counting as more than the budget
                med = np.median(first.fillna(np.inf).to_numpy(float))
                shown = f"{med:,.0f}" if np.isfinite(med) else f"> {budget:,}"
                lines.append(
                    f"| {box} | {_rate_text(box)} | {method} | {budget:,} | {found} / {len(sub)} | {shown} |"
                )
    lines += ["", "| box | supervisor | counted | in L at t_end | median t_enter [s] | mean switches |"
              " phi_v not decreasing | more than one switch inside L |",
              "|---|---|---:|---:|---:|---:|---:|---:|"]  # fmt: skip
    for path in sorted(HERE.glob("cost-*.json")):
        cost = json.loads(path.read_text())
        for supervisor in ("theorem", "strict"):
            c = cost[supervisor]
            share = c["settled"] / c["counted"]
            lines.append(
                f"| {cost['box']} | {supervisor} | {c['counted']:,} | {c['settled']:,} ({share:.1%}) |"
                f" {c['median_t_enter']:.3f} | {c['mean_n_switch']:.2f} | {c['fails']['phi_decreasing']} |"
                f" {c['fails']['at_most_one_inside']} |"
            )
    audits = sorted(HERE.glob("audit-*.parquet"))
    if audits:
        lines += ["", "| box | claim | seeds | simulations each | counterexamples | least margin seen |",
                  "|---|---|---:|---:|---:|---:|"]  # fmt: skip
        for path in audits:
            a = pd.read_parquet(path)
            for claim, g in a.groupby("claim", sort=False):
                lines.append(
                    f"| {g['box'].iloc[0]} | {claim} | {len(g)} | {int(g['simulations'].max()):,} |"
                    f" {int(g['counterexamples'].sum())} | {g['least_margin'].min():.3g} |"
                )
    lines += _dtcheck_lines()
    lines += _conditional_lines()
    return "\n".join(lines)


def figure() -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    tables = [pd.read_parquet(p) for p in sorted(HERE.glob("table-*.parquet"))]
    fig, axes = plt.subplots(1, len(tables), figsize=(5.5 * len(tables), 4.2), squeeze=False)
    colors = {"subset": "tab:green", "lines": "tab:blue", "cma-es": "tab:orange", "random": "tab:gray"}
    for ax, t in zip(axes[0], tables, strict=True):
        for method, color in colors.items():
            runs = t[(t["method"] == method) & (t["budget"] == BUDGETS[-1])]
            for _, run in runs.iterrows():
                best = np.asarray(run["best"], dtype=float)
                ax.plot(np.arange(1, len(best) + 1), best, color=color, lw=0.8, alpha=0.6)
            ax.plot([], [], color=color, label=f"{method} ({len(runs)} seeds)")
        ax.axhline(0, color="k", lw=0.8)
        ax.set_xscale("log"), ax.set_ylim(-0.1, 0.6)
        ax.set_xlabel("robot simulations"), ax.set_ylabel("best objective so far (tanh of the margin)")
        ax.set_title(f"{t['box'].iloc[0]}: phi_decreasing, budget {BUDGETS[-1]:,}")
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(HERE / "convergence.png", dpi=110)

    # The margin along lines through box B's shrunk counterexample: a sawtooth
    from mechanism import EXAMPLE

    import passwmr
    from passwmr.falsify.margins import margins

    fig, axes = plt.subplots(1, 3, figsize=(14, 3.6))
    for ax, (name, lo, hi) in zip(
        axes, (("b", 20, 35), ("theta0", -0.3, 0.7), ("k_w", 500, 2000)), strict=True
    ):
        values = np.linspace(lo, hi, 301)
        for switching, style in (("event", "-"), ("grid", ":")):
            r = passwmr.simulate({**EXAMPLE, name: values}, dt=1e-3, t_end=3.0, log_switches=4096,
                                 switching=switching)  # fmt: skip
            m = margins(r.summary.reset_index(drop=True), r.switches)["margin_phi_decreasing"].to_numpy()
            ax.plot(values, m, lw=0.9, ls=style, label=f"switching = {switching!r}")
        ax.axhline(0, color="k", lw=0.8)
        ax.axvline(EXAMPLE[name], color="tab:red", lw=0.8, ls=":")
        ax.set_xlabel(name), ax.set_ylabel("margin_phi_decreasing")
        ax.legend(fontsize=7)
    fig.suptitle("box B's shrunk grid counterexample (dotted red), one column varied: a sawtooth")
    fig.tight_layout()
    fig.savefig(HERE / "landscape.png", dpi=110)


if __name__ == "__main__":
    p = argparse.ArgumentParser()
    p.add_argument("what", choices=["sample", "table", "audit", "dtcheck", "conditional", "report", "figure"])
    p.add_argument("box", nargs="?")
    p.add_argument("--robots", type=int, default=100_000)
    p.add_argument("--seeds", type=int, default=10)
    p.add_argument("--claim", default="phi_decreasing")
    p.add_argument("--methods", nargs="+", default=list(METHODS), choices=METHODS)
    p.add_argument("--supervisors", nargs="+", default=["theorem", "strict"], choices=["theorem", "strict"])
    a = p.parse_args()
    if a.what == "sample":
        print(sample(a.box, a.robots, a.claim, tuple(a.supervisors)))
    elif a.what == "table":
        table(a.box, a.seeds, a.claim, tuple(a.methods))
    elif a.what == "audit":
        audit(a.box, a.seeds)
    elif a.what == "dtcheck":
        dtcheck()
    elif a.what == "conditional":
        conditional(a.box, a.robots, a.claim)
    elif a.what == "report":
        print(report())
    else:
        figure()
