"""Subset simulation (Au and Beck 2001), the rare-event method of structural reliability, as a
search: a chain of nested levels {objective <= c_1} > {objective <= c_2} > ... each holding a share
P0 of the last, sampled by Markov chains that never leave the level.

Why it suits Theorem 1's failures (sweeps/falsification/README.md): the margin is a sawtooth, its
low values lie in thin slabs at the foot of its cliffs, scattered over a corner of the box. A local
search from one screened robot sees one tooth; a Gaussian fitted to the best robots (the
cross-entropy method) smears the slabs out. The chains of subset simulation move only inside the
level set, however thin and scattered it is, and each level keeps the robots of lowest margin
among those samples: the levels close in on the failures at a cost of about N per factor 1/P0 of
rarity, with no model of the landscape.

Each chain step is the conditional sampling of Papaioannou et al. (2015) in standard normal
coordinates z (u = Phi(z), so the box's own distribution is the standard normal): the candidate
z' = rho z + sqrt(1 - rho^2) xi keeps that distribution, and it is accepted if it stays in the
level. The step sigma = sqrt(1 - rho^2) is adapted towards an acceptance of 0.44. The chains of a
level advance together: one generation is one robot per chain, one batch through the core. After
LEVELS levels (about 1e-3 of the box's robots each) the rest of the budget walks down to the foot of
the margin's cliffs from the lowest robots seen (lines.py): at that depth a counterexample is
usually a short walk away (the README's 10,000-robot searches).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator

import numpy as np
from scipy.special import ndtr, ndtri

P0 = 0.1  # the share of a level's samples that seed the next (the method's usual choice)
SIGMA = 0.3  # the first chain step, in standard normal units
ACCEPT = 0.44  # the acceptance the step is adapted towards
# Levels before `then` (run.py: line searches from the lowest robots seen, lines.py): on held-out
# seeds 10-29 at a budget of 1,000, 3 found on 18 (box-b) and 16 (box-a) of 20, levels to the end on
# 16 and 13, 2 levels on 14 and 16 (sweeps/falsification/README.md)
LEVELS = 3
_EDGE = 1e-12  # u is kept inside (0, 1), where Phi^-1 is finite


def subset_simulation(
    dim: int, rng: np.random.Generator, level: int, then: Callable | None = None, levels: int = LEVELS
) -> Iterator[tuple[np.ndarray, int, Callable]]:
    """Generations over [0, 1]^dim, as search.cma_es yields them: `level` random points (the
    first level, restart 0), then per level (restart = its number) the chains seeded by the P0
    lowest of the last level's `level` samples, one generation a step, until they hold `level`
    samples again. With `then`, after `levels` levels the generations of then(u, objectives) of
    every robot seen (restarts numbered on); without, levels to the end."""
    u = rng.uniform(0.0, 1.0, (max(level, 2), dim))
    values: list[float] = []
    yield u, 0, values.extend
    z, f = ndtri(np.clip(u, _EDGE, 1 - _EDGE)), np.asarray(values, dtype=float)
    n, sigma, number = len(u), SIGMA, 1
    seen_z, seen_f = [z], [f]
    while then is None or number <= levels:
        seeds = max(1, int(P0 * n))
        order = np.argsort(f, kind="stable")[:seeds]
        c = f[order[-1]]  # the level: the seeds' largest objective
        chain_z, chain_f = z[order].copy(), f[order].copy()
        states_z, states_f = [chain_z.copy()], [chain_f.copy()]
        steps = -(-n // seeds) - 1  # each chain's length beyond its seed
        for step in range(steps):
            proposal = np.sqrt(1.0 - sigma**2) * chain_z + sigma * rng.standard_normal(chain_z.shape)
            values = []
            yield ndtr(proposal), number, values.extend
            fv = np.asarray(values, dtype=float)
            seen_z.append(proposal)
            seen_f.append(fv)
            accept = fv <= c
            chain_z[accept], chain_f[accept] = proposal[accept], fv[accept]
            states_z.append(chain_z.copy())
            states_f.append(chain_f.copy())
            # Robbins-Monro on log sigma towards the target acceptance, sigma in (0, 1)
            sigma = float(np.clip(sigma * np.exp((accept.mean() - ACCEPT) / np.sqrt(step + 1)), 0.01, 0.99))
        z, f = np.vstack(states_z)[:n], np.concatenate(states_f)[:n]
        number += 1
    # after `levels` levels: `then` from every robot seen (e.g. lines.lines_from)
    for points, restart, tell in then(ndtr(np.vstack(seen_z)), np.concatenate(seen_f)):
        yield points, restart + number, tell
