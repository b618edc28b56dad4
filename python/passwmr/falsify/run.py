"""The falsification loop: generations of a search through the core until a confirmed
counterexample (or, with all=True, the budget), and the files it writes."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from .._robots import COLUMNS
from .._simulate import integer
from ..errors import InvalidInputError
from ..sweep.spec import Spec, parse, parse_file
from .box import Box, box
from .crossentropy import cross_entropy
from .evaluate import evaluate, evaluate_columns
from .lines import line_search, lines_from
from .margins import CLAIMS
from .search import cma_es, random_search
from .shrink import shrink
from .subset import subset_simulation

METHODS = ("cma-es", "random", "lines", "cross-entropy", "subset")


@dataclass
class Falsification:
    """What a falsification found. `first` is the number of robot simulations of the search up to
    and including the first counterexample (None if none); `simulations` those it ran in all."""

    claim: str
    method: str
    budget: int
    seed: int
    simulations: int
    first: int | None
    counterexamples: pd.DataFrame
    search: pd.DataFrame
    shrunk: pd.DataFrame
    settings: dict
    seconds: float = 0.0
    restarts: int = 0
    notes: list[str] = field(default_factory=list)

    @property
    def found(self) -> bool:
        return self.first is not None

    def report(self) -> str:
        s = self.search
        counted = int(s["counted"].sum())
        lines = [
            f"falsify {self.claim} ({self.method}, seed {self.seed}): {self.simulations} robot simulations"
            f" of a budget of {self.budget}, {self.seconds:.1f} s; {counted} of them hypothesis-holding"
            " with status ok",
            "  only hypothesis-holding robots (c_m > 0, c_m delta_o >= factor delta_m, decoupled) whose run"
            ' is "ok" count as counterexamples',
        ]
        if self.found:
            best = self.counterexamples.iloc[0]
            lines.append(f"  simulations to the first counterexample: {self.first}")
            lines.append(
                f"  counterexamples: {len(self.counterexamples)}; the first has margin {best['margin']:.4g}"
            )
            if len(self.shrunk):
                sh = self.shrunk.iloc[0]
                lines.append(
                    f"  shrunk ({int(sh['digits'])} significant digits, margin {sh['margin']:.4g}): "
                    + ", ".join(f"{k} = {sh[k]:g}" for k in self.shrunk.attrs.get("names", ()))
                )
        else:
            lines.append(
                f"  no counterexample within the budget; the least margin seen:"
                f" {np.nanmin(s[CLAIMS[self.claim]].where(s['counted'])):.4g}"
            )
        lines.extend(f"  note: {n}" for n in self.notes)
        return "\n".join(lines)

    def write(self, out: str | Path) -> Path:
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        self.counterexamples.to_parquet(out / "counterexamples.parquet", index=False)
        self.search.to_parquet(out / "search.parquet", index=False)
        self.shrunk.to_parquet(out / "shrunk.parquet", index=False)
        return out


def falsify(
    spec,
    *,
    claim: str = "phi_decreasing",
    budget: int = 1000,
    seed: int = 0,
    method: str = "subset",
    all: bool = False,
    shrink_first: bool = True,
    supervisor: str | None = None,
    decouple: bool | None = None,
    popsize: int | None = None,
    screen: int | None = None,
    threads: int | None = None,
    out: str | Path | None = None,
) -> Falsification:
    """Search the box of a sweep spec for a hypothesis-holding robot that breaks a claim of Theorem 1.

    Parameters
    ----------
    spec : str, Path, dict or passwmr.sweep.Spec
        A sweep spec (TOML file, its parsed dict, or a Spec). Its distributions define the box:
        every column with a dist (uniform and loguniform: their bounds; normal: mean +- 4 std;
        choice) or a grid is searched, fixed columns stay fixed, expressions of columns and the
        polar start are computed as in the sweep. The spec's dt [s], t_end [s], world and arm
        (supervisor, decouple) are the run's; sweep.samples, replicates, method and seed are not used.
    claim : str
        The claim to break (default "phi_decreasing"): "phi_decreasing" (phi_v strictly
        decreasing between switches outside L), "at_most_one_inside" (at most one switch inside L),
        "premise_all" (every switch met conditions 1)-2)), "entered" (in L at t_end), or
        "ratio_min_over_c_m" ((13): dist to M_new >= c_m sqrt(phi_v) at every switch outside L).
    budget : int
        Robot simulations the search may run (default 1000), each candidate counted once, a
        candidate the core refuses (e.g. no bound (15) > 0) too. The confirming rerun and the
        shrinking are counted apart (`Falsification.search` has every one of the search's).
    seed : int
        Seed of the search (default 0); the same seed gives the same search.
    method : str
        "subset" (default: subset simulation, nested levels of lower margin, each sampled by
        Markov chains that stay inside it; after 3 levels, the line searches of "lines" from the
        lowest robots seen, then CMA-ES; the best at a budget of 1,000 in the falsification study),
        "cma-es" (CMA-ES of the `cmaes` package over the unit box, restarts with doubled
        population), "lines" (line searches along every coordinate from the
        best screened robots to the foot of the margin's cliffs, then CMA-ES), "cross-entropy" (a
        Gaussian refitted to the best robots seen) or "random" (the spec's own distributions,
        batches of 256): the baseline. sweeps/falsification/README.md compares them.
    all : bool
        Keep searching after the first counterexample, to the budget (default False: stop there).
    shrink_first : bool
        Also look for a simpler version of the first counterexample (default True): its searched
        columns rounded to the fewest significant digits that still break the claim.
    supervisor, decouple : optional
        The arm to search when the spec runs more than one (default: the spec's only arm).
    popsize : int, optional
        CMA-ES's first population (default 4 + 3 ln(dim), the usual); each restart doubles it.
    screen : int, optional
        CMA-ES first evaluates this many random points in one batch (default budget // 4) and
        restarts from the best of them in turn, each a local search; 0: restarts from random points.
        For "subset", the robots per level (default budget // 5), the first level random points.
    threads : int, optional
        Threads of each batch (default: every core); results do not depend on it.
    out : str or Path, optional
        A directory to write counterexamples.parquet (one row per violating robot: every input
        column of simulate, dt, t_end, supervisor, decouple, the claim, its margin and the index of
        the simulation that found it), search.parquet (every robot evaluated, its margins and
        objective) and shrunk.parquet.

    Returns
    -------
    Falsification
        `.found`, `.first` (robot simulations to the first counterexample, None if none),
        `.counterexamples`, `.search`, `.shrunk`, `.report()` (the text `passwmr falsify` prints).

    A counterexample is a robot whose hypotheses hold (c_m > 0, c_m delta_o >= factor delta_m with
    the spec's bounds.factor, default 10, and the law decoupled), whose run ends with status "ok" (not
    diverged, collided, or flagged inaccurate by the energy balance), and whose summary breaks the
    claim; it is confirmed by simulating its row alone, which must break the claim again with the
    same margin. The search minimizes the claim's margin (docs/semantics.md, "Margins").
    """
    started = time.perf_counter()
    spec = _spec(spec)
    if claim not in CLAIMS:
        raise InvalidInputError(f"claim = {claim!r}: expected one of {', '.join(CLAIMS)}")
    if method not in METHODS:
        raise InvalidInputError(f"method = {method!r}: expected one of {', '.join(METHODS)}")
    budget = integer("budget", budget, 1, 10**12)
    seed = integer("seed", seed, 0, 2**63 - 1)
    b = box(spec, supervisor, decouple)
    rng = np.random.default_rng([seed, 0x5EED])
    if screen is None:  # subset simulation: 3 levels of a fifth of the budget, then lines
        screen = budget // 5 if method == "subset" else budget // 4
    else:
        screen = integer("screen", screen, 0, budget)
    if popsize is not None:
        popsize = integer("popsize", popsize, 2, 10**6)
    if method == "subset":

        def walk(u, f):  # after the levels: lines from the lowest robots seen, then CMA-ES
            return lines_from(u, f, lambda: cma_es(b.dim, rng, popsize, 0))

        search = subset_simulation(b.dim, rng, screen, then=walk)
    elif method == "cross-entropy":
        search = cross_entropy(b.dim, rng, screen)
    elif method == "lines":
        search = line_search(b.dim, rng, screen, then=lambda: cma_es(b.dim, rng, popsize, 0))
    elif method == "cma-es":
        search = cma_es(b.dim, rng, popsize, screen)
    else:
        search = random_search(b.dim, rng)
    frames, found, first, used, restarts = [], [], None, 0, 0
    for points, restart, tell in search:
        take = min(len(points), budget - used)
        frame = evaluate(b, points[:take], used, claim, threads=threads)
        frame.insert(1, "restart", restart)
        frames.append(frame)
        restarts = restart
        used += take
        hits = frame.loc[frame["violated"]]
        if len(hits):
            confirmed = _confirm(b, hits, claim, threads)
            if len(confirmed) and first is None:
                first = int(confirmed["simulation"].iloc[0]) + 1
            found.append(confirmed)
        if take < len(points) or used >= budget or (first is not None and not all):
            break
        tell(frame["objective"].tolist())
    table = pd.concat(frames, ignore_index=True)
    counter = _counterexamples(b, found, claim)
    shrunk = pd.DataFrame()
    if shrink_first and len(counter):
        row, _ = shrink(b, counter.iloc[0], claim, used, threads=threads)
        shrunk = pd.DataFrame([row])
        shrunk["margin"] = shrunk[CLAIMS[claim]]
        shrunk["claim"] = claim
        shrunk.attrs["names"] = [n for n in b.names if n in COLUMNS] + (
            ["x0", "y0"] if "radius" in b.names else []
        )
        shrunk = _with_settings(b, shrunk)
    result = Falsification(
        claim=claim, method=method, budget=budget, seed=seed, simulations=used, first=first,
        counterexamples=counter, search=table, shrunk=shrunk, settings=b.settings(),
        seconds=time.perf_counter() - started, restarts=restarts,
    )  # fmt: skip
    if out is not None:
        result.write(out)
    return result


def _spec(spec) -> Spec:
    if isinstance(spec, Spec):
        return spec
    if isinstance(spec, dict):
        return parse(spec)
    if isinstance(spec, (str, Path)):
        return parse_file(spec)
    raise InvalidInputError(f"spec = {spec!r}: expected a path to a TOML spec, a dict or a Spec")


def _confirm(b: Box, hits: pd.DataFrame, claim: str, threads) -> pd.DataFrame:
    """The hits that break the claim again, with the same margin, when simulated alone."""
    keep = []
    for _, row in hits.iterrows():
        again = evaluate_columns(b, {k: np.array([row[k]]) for k in COLUMNS}, int(row["simulation"]), claim,
                                 threads=1).iloc[0]  # fmt: skip
        margin, before = again[CLAIMS[claim]], row[CLAIMS[claim]]
        same = margin == before or (math.isnan(margin) and math.isnan(before))
        keep.append(bool(again["violated"]) and same)
    return hits.loc[keep]


def _with_settings(b: Box, frame: pd.DataFrame) -> pd.DataFrame:
    s = b.settings()
    for k in ("dt", "t_end", "supervisor", "decouple", "controller"):
        frame[k] = s[k]
    return frame


def _counterexamples(b: Box, found: list[pd.DataFrame], claim: str) -> pd.DataFrame:
    columns = ["simulation", "restart", *COLUMNS]
    if not found or not sum(len(f) for f in found):
        frame = pd.DataFrame({c: pd.Series(dtype=float) for c in columns})
        frame["claim"], frame["margin"] = pd.Series(dtype=str), pd.Series(dtype=float)
        return _with_settings(b, frame)
    hits = pd.concat(found, ignore_index=True)
    kept = [*columns, *(c for c in hits.columns if c.startswith("margin_")), "status", "n_switch",
            "n_switch_inside"]  # fmt: skip
    frame = hits[kept].copy()
    frame["claim"] = claim
    frame["margin"] = hits[CLAIMS[claim]].to_numpy()
    return _with_settings(b, frame)
