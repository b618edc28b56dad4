"""The searches over a box: CMA-ES with increasing-population restarts (IPOP), and plain random
sampling of the same box as the baseline. Each generation is one batch through the core."""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator

import numpy as np

from ..errors import PasswmrError

SIGMA0 = 0.3  # the initial step, in units of the box's side
TOLERANCE = 1e-9  # a restart once the step falls below this (the search has converged)


def _cmaes():
    try:
        import cmaes
    except ModuleNotFoundError:
        raise PasswmrError(
            "falsify needs the CMA-ES package `cmaes`: pip install cmaes (or pip install passwmr[falsify])"
        ) from None
    return cmaes


def cma_es(dim: int, rng: np.random.Generator, popsize: int | None = None) -> Iterator[tuple[np.ndarray, Callable]]:
    """Generations of IPOP-CMA-ES over [0, 1]^dim: yields (points, tell), where tell(objectives)
    gives the objectives of those points (lower is closer to a counterexample). A restart begins from
    a fresh random mean with the population doubled, when CMA-ES stops (its own criteria) or stalls
    (no better best for 10 + 30 dim / popsize generations)."""
    cmaes = _cmaes()
    bounds = np.tile([0.0, 1.0], (dim, 1))
    pop = popsize or 4 + int(3 * math.log(max(dim, 1)))
    restart = 0
    while True:
        es = cmaes.CMA(mean=rng.uniform(0.0, 1.0, dim), sigma=SIGMA0, bounds=bounds,
                       seed=int(rng.integers(2**31)), population_size=pop)  # fmt: skip
        best, stalled, patience = math.inf, 0, 10 + math.ceil(30 * dim / pop)
        while True:
            points = np.array([es.ask() for _ in range(pop)])
            values: list[float] = []
            yield points, restart, values.extend
            es.tell(list(zip(points, values, strict=True)))
            stalled = 0 if min(values) < best else stalled + 1
            best = min(best, min(values))
            if es.should_stop() or stalled > patience:
                break
        restart += 1
        pop *= 2


def random_search(dim: int, rng: np.random.Generator, batch: int = 256):
    """Plain random sampling of the box (the spec's own distributions), in batches."""
    while True:
        values: list[float] = []
        yield rng.uniform(0.0, 1.0, (batch, dim)), 0, values.extend
