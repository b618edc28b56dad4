"""The cross-entropy method (Rubinstein's adaptive importance sampling for rare events) over the
unit box: sample a Gaussian, refit it to the elite (the lowest objectives seen so far), repeat.

Theorem 1's failures are rare and scattered (sweeps/falsification/README.md), but they gather in
a corner of each box (high b_w and k_w, low b): a distribution fitted to the robots of smallest
margin learns that corner from a random screen and then samples it densely, where a local search
from one screened robot (CMA-ES's restarts, or lines.py) sees only its own tooth of the margin's
sawtooth. Each generation is one batch through the core.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator

import numpy as np

BATCH = 100  # robots per generation
ELITE = 0.1  # the elite: this share of the points seen so far (at least ELITE_MIN of them)
ELITE_MIN = 20
SMOOTHING = 0.7  # weight of the new fit against the last (the method's usual alpha)
FLOOR = 0.02  # the least standard deviation per coordinate, in units of the box's side


def cross_entropy(
    dim: int, rng: np.random.Generator, screen: int
) -> Iterator[tuple[np.ndarray, int, Callable]]:
    """Generations over [0, 1]^dim, as search.cma_es yields them: `screen` random points
    (restart 0), then batches of BATCH from the Gaussian fitted to the elite (restart = the
    generation). The covariance is shrunk halfway to its diagonal and floored at FLOOR^2, so that
    a few elite points in many dimensions still give a proper spread."""
    points = rng.uniform(0.0, 1.0, (max(screen, BATCH), dim))
    values: list[float] = []
    yield points, 0, values.extend
    seen, scores = points, np.asarray(values, dtype=float)
    mean, cov = None, None
    generation = 1
    while True:
        k = max(ELITE_MIN, int(ELITE * len(seen)))
        elite = seen[np.argsort(scores, kind="stable")[:k]]
        fit_mean = elite.mean(axis=0)
        sample_cov = np.cov(elite, rowvar=False)
        fit_cov = 0.5 * sample_cov + 0.5 * np.diag(np.diag(sample_cov)) + FLOOR**2 * np.eye(dim)
        if mean is None:
            mean, cov = fit_mean, fit_cov
        else:
            mean = SMOOTHING * fit_mean + (1 - SMOOTHING) * mean
            cov = SMOOTHING * fit_cov + (1 - SMOOTHING) * cov
        batch = np.clip(rng.multivariate_normal(mean, cov, BATCH, method="cholesky"), 0.0, 1.0)
        values = []
        yield batch, generation, values.extend
        seen = np.vstack([seen, batch])
        scores = np.concatenate([scores, values])
        generation += 1
