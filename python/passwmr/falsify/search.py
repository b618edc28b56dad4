"""The searches over a box: CMA-ES with increasing-population restarts (IPOP), and plain random
sampling of the same box as the baseline. Each generation is one batch through the core."""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator

import numpy as np

from ..errors import PasswmrError

SIGMA0 = 0.3  # the initial step from a random point, in units of the box's side
PATIENCE_LOCAL = 10  # generations without a better best before a local search gives up
SIGMA_LOCAL = 0.03  # the initial step from a screened point: a search of its neighbourhood


def _cmaes():
    try:
        import cmaes
    except ModuleNotFoundError:
        raise PasswmrError(
            "falsify needs the CMA-ES package `cmaes`: pip install cmaes (or pip install passwmr[falsify])"
        ) from None
    return cmaes


def cma_es(
    dim: int, rng: np.random.Generator, popsize: int | None = None, screen: int = 0
) -> Iterator[tuple[np.ndarray, int, Callable]]:
    """Generations over [0, 1]^dim: yields (points, restart, tell), where tell(objectives) gives
    the objectives of those points (lower is closer to a counterexample).

    First `screen` random points in one batch (restart 0); then CMA-ES runs, each restart from the
    best screened point not yet used (a fresh random one once they run out, or without screening),
    with the step SIGMA_LOCAL from a screened point and SIGMA0 from a random one. A run ends when
    CMA-ES stops (its own criteria) or stalls (no better best for PATIENCE_LOCAL generations from a
    screened point, 10 + 30 dim / popsize from a random one); each restart from a random point
    doubles the population (IPOP)."""
    cmaes = _cmaes()
    bounds = np.tile([0.0, 1.0], (dim, 1))
    pop = popsize or 4 + int(3 * math.log(max(dim, 1)))
    starts: list[np.ndarray] = []
    restart = 0
    if screen:
        points = rng.uniform(0.0, 1.0, (screen, dim))
        values: list[float] = []
        yield points, restart, values.extend
        starts = [points[i] for i in np.argsort(values, kind="stable")]
        restart += 1
    while True:
        local = bool(starts)
        mean = starts.pop(0) if local else rng.uniform(0.0, 1.0, dim)
        sigma = SIGMA_LOCAL if local else SIGMA0
        es = cmaes.CMA(mean=np.clip(mean, 1e-9, 1 - 1e-9), sigma=sigma, bounds=bounds,
                       seed=int(rng.integers(2**31)), population_size=pop)  # fmt: skip
        best, stalled = math.inf, 0
        patience = PATIENCE_LOCAL if local else 10 + math.ceil(30 * dim / pop)
        while True:
            points = np.array([es.ask() for _ in range(pop)])
            values = []
            yield points, restart, values.extend
            es.tell(list(zip(points, values, strict=True)))
            stalled = 0 if min(values) < best else stalled + 1
            best = min(best, min(values))
            if es.should_stop() or stalled > patience:
                break
        restart += 1
        if not local:
            pop *= 2


def random_search(dim: int, rng: np.random.Generator, batch: int = 256):
    """Plain random sampling of the box (the spec's own distributions), in batches."""
    while True:
        values: list[float] = []
        yield rng.uniform(0.0, 1.0, (batch, dim)), 0, values.extend
