"""The sphere world (ref. [14]): circular obstacles inside a circular boundary, for the
Rimon-Koditschek navigation potential that `simulate(..., world=SphereWorld(...))` uses instead
of the quadratic one."""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass(frozen=True)
class SphereWorld:
    """The free space: the disc of `radius` about `center` minus the `obstacles` discs (x, y, r).

    `kappa` is the navigation function's exponent; large enough, it has no spurious minima.
    Near the goal the potential equals the quadratic k_v/2 |q - q_d|^2 of each robot.
    """

    obstacles: tuple[tuple[float, float, float], ...] = field(default_factory=tuple)
    radius: float = 10.0
    center: tuple[float, float] = (0.0, 0.0)
    kappa: float = 4.0

    def as_dict(self) -> dict:
        return {
            "obstacles": [tuple(map(float, o)) for o in self.obstacles],
            "radius": float(self.radius),
            "center": tuple(map(float, self.center)),
            "kappa": float(self.kappa),
        }
