"""A search along lines to the foot of the margin's cliffs.

Along any column the margin of "phi_decreasing" is a sawtooth (sweeps/falsification/landscape.png):
it falls continuously as the first switch's kappa_v nears kappa_max, then jumps up where the switch
moves to the robot's next pass through the strip. Counterexamples sit at the foot of the cliffs, in
slabs too thin for a Gaussian step to land in reliably. So from the best screened robots this
search walks each coordinate line downhill, doubling its step while the objective falls, and once a
step overshoots (the objective rises: a cliff, or the slope turning) bisects that bracket, keeping
the lower end: it converges on the lowest point of the line next to the cliff, where the slab is.
Every generation advances the most promising lines (lowest objective so far) by one robot each, in
one batch. When every line has ended, the remaining budget goes to CMA-ES restarts (search.py).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np

STEP = 0.02  # the first step along a line, in units of the box's side
HALVINGS = 12  # a bracket is closed at STEP / 2^HALVINGS (about 5e-6 of the side)
PATIENCE = 3  # first halvings of a bracket that never leave its low end: a slope rising, not a cliff
WIDTH = 32  # lines advanced per generation
STARTS = 8  # screened robots whose lines are walked, best first
RESPAWN = True  # a closed line lower than every start so far starts the lines of the other axes


@dataclass(eq=False)  # lines are compared by identity (list.remove)
class _Line:
    a: np.ndarray  # the lowest point of the line so far
    fa: float  # its objective
    d: np.ndarray  # the unit direction
    step: float  # expanding: the next step from a; bisecting: the bracket's length
    start: int  # rank of the screened robot it started from (its `restart`)
    bracketed: bool = False
    stuck: int = 0  # halvings of the bracket, none of which left its low end (-1: one did)
    x: np.ndarray | None = None  # the point being evaluated

    def next_point(self) -> np.ndarray | None:
        h = self.step / 2 if self.bracketed else self.step
        x = np.clip(self.a + h * self.d, 0.0, 1.0)
        return None if np.array_equal(x, self.a) else x

    def told(self, fx: float) -> None:
        if fx < self.fa:  # lower: move there (and keep expanding, or halve the bracket)
            self.a, self.fa = self.x, fx
            self.stuck = -1 if self.bracketed else 0
            self.step = self.step / 2 if self.bracketed else 2 * self.step
        elif self.bracketed:
            self.step /= 2  # the lower half holds the bracket's low end
            self.stuck += int(self.stuck >= 0)
        else:
            self.bracketed = True  # overshot: a cliff or the slope's turn lies within the step

    @property
    def closed(self) -> bool:
        return self.bracketed and (self.step < STEP / 2**HALVINGS or self.stuck >= PATIENCE)


def line_search(
    dim: int, rng: np.random.Generator, screen: int, then: Callable[[], Iterator]
) -> Iterator[tuple[np.ndarray, int, Callable]]:
    """Generations over [0, 1]^dim, as search.cma_es yields them: `screen` random points (restart
    0), then the lines along every coordinate, both ways, from the STARTS best screened points
    (restart = 1 + the point's rank), then the generations of `then()` (restarts numbered on)."""
    points = rng.uniform(0.0, 1.0, (max(screen, 1), dim))
    values: list[float] = []
    yield points, 0, values.extend
    yield from lines_from(points, np.asarray(values, dtype=float), then)


def lines_from(
    points: np.ndarray, values: np.ndarray, then: Callable[[], Iterator]
) -> Iterator[tuple[np.ndarray, int, Callable]]:
    """The lines from the STARTS lowest of `points` (objectives `values`, already evaluated), then
    the generations of `then()`; restarts numbered from 1 as in line_search. A line that closes
    lower than every start and every line closed before it starts the lines of the other axes from
    its foot (RESPAWN): a walk along the foot of the cliff, axis by axis."""
    dim = points.shape[1]
    values = np.asarray(values, dtype=float)
    order = np.argsort(values, kind="stable")[:STARTS]
    lines = [
        _Line(points[i].copy(), float(values[i]), sign * np.eye(dim)[axis], STEP, rank + 1)
        for rank, i in enumerate(order)
        for axis in range(dim)
        for sign in (1.0, -1.0)
    ]
    floor = float(np.min(values[order])) if len(order) else np.inf  # the lowest start so far
    while lines:
        for line in [line for line in lines if line.closed]:
            if RESPAWN and line.fa < floor:  # walk on from the foot of the cliff along the other axes
                floor = line.fa
                axis = int(np.flatnonzero(line.d)[0])
                lines += [_Line(line.a.copy(), line.fa, sign * np.eye(dim)[k], STEP, line.start)
                          for k in range(dim) if k != axis for sign in (1.0, -1.0)]  # fmt: skip
        lines = [line for line in lines if not line.closed]
        active = []
        for line in sorted(lines, key=lambda line: line.fa):
            line.x = line.next_point()
            if line.x is None:  # at the box's face: nowhere left to go
                lines.remove(line)
            elif len(active) < WIDTH:
                active.append(line)
        if not active:
            break
        values = []
        yield np.array([line.x for line in active]), min(line.start for line in active), values.extend
        for line, fx in zip(active, values, strict=True):
            line.told(fx)
    for points, restart, tell in then():
        yield points, restart + STARTS + 1, tell
