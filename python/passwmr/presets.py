"""The paper's simulations of Sec. IV as presets: Fig. 4, Fig. 5 and the rotating submanifold.

The paper gives no parameter values. These were found with passwmr.simulate by the search that
docs/presets.md describes, so that each run has the switch counts and times the paper reports.
`passwmr.simulate(p.robots, **p.settings)` reproduces each (as does passwmr.reference.simulate,
whose twin of the "rotating" supervisor is passwmr.rotating.simulate).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from .errors import InvalidInputError

if TYPE_CHECKING:
    from ._result import Result
    from .team.presets import TeamPreset

__all__ = ["Preset", "get", "names"]

# --- The robot and the potential, shared by every preset ---------------------------------------
_ROBOT = {
    "m": 1.0,  # mass [kg] (D in (2)); a unit mass, the paper gives none
    "inertia": 1.0,  # I = I_c + m d^2 [kg m^2] (2); a unit inertia
    "d": 0.05,  # d >= 0, centre of mass ahead of the axle [m] (Sec. II); != 0 so that the
    #             decoupling term of (6) has something to cancel; under (6) its value does not matter
    "k_v": 2.0e4,  # phi_v = k_v/2 (x^2 + y^2) (Sec. IV); alpha = sqrt(2/k_v) = 0.01 m/sqrt(J), and
    #                omega_v = sqrt(k_v/m) = 141 rad/s: the v-dynamics (8) far faster than (9)
    "delta_o": 10.0,  # performance bound [sqrt(J)]: L = disc of radius alpha*delta_o = 0.1 m, a
    #                   tenth of the 1 m start distance
    "delta_m": 0.01,  # strip thickness [m] (Theorem 1); alpha*delta_o = 10 delta_m, "alpha
    #                   delta_o >> delta_m" of Sec. III, and the robot is inside it at every switch
    "x_d": 0.0,  # (x_d, y_d, theta_d) = 0 "without losing generality" (Sec. III)
    "y_d": 0.0,
}


@dataclass(frozen=True)
class Preset:
    """One robot and the keyword arguments of `passwmr.simulate`."""

    name: str
    title: str
    robots: dict = field(repr=False)
    settings: dict = field(repr=False)

    def run(self, *, reference: bool = False, **overrides: Any) -> Result:
        """Simulate the preset (settings updated by `overrides`, e.g. record_every=10).

        reference=True uses passwmr.reference.simulate instead of the Rust core.
        """
        settings = {**self.settings, **overrides}
        if reference:
            from .reference import simulate
        else:
            from ._simulate import simulate
        return simulate(self.robots, **settings)


def _fig4() -> Preset:
    robots = {
        **_ROBOT,
        "x0": 0.5,  # start off both submanifolds, 1 m above the goal: Prop. 1 first brings it to
        "y0": 1.0,  # M_1 (the y-axis) at (0, 1) before the first switch; any x0 gives the same run
        "theta0": 0.0,  # at rest, heading theta_1
        "theta1": 0.0,  # theta_1 = 0 (Sec. IV): M_1 is the y-axis
        "theta2": math.pi / 2,  # theta_2 = pi/2 (Sec. IV): M_2 is the x-axis
        "sigma0": 1.0,
        "b": 106.0,  # fitted (docs/presets.md): the spec holds for b in [104.5, 107.25]; 106 puts
        #              the crossing of delta_o^2 midway (in log phi) between the 35th and 36th switches
        "k_w": 400.0,  # omega_w = sqrt(k_w/I) = 20 rad/s, critically damped with b_w: theta settles
        "b_w": 40.0,  # to 1e-3 of a quarter turn within tau_d
        "tau_d": 0.5,  # dwell [s]: "35 switchings ... around 17.5 s" (Sec. IV) is 35 x 0.5 s
    }
    settings = {
        "dt": 1e-3,  # RK4 step [s]; the counts and times are the same for dt = 5e-4 and 2e-3
        "t_end": 25.0,  # 7 s past the 36th switch: long enough to see no further switch
        "supervisor": "dwell",  # "a long enough dwell-time" (Sec. IV); "theorem" gives the same run
        "log_switches": 64,
        "switching": "grid",  # the sampled-data supervisor: docs/presets.md's numbers are the grid's
    }
    return Preset("fig4", "Fig. 4: theta_1 = 0, theta_2 = pi/2 (36 switches)", robots, settings)


def _fig5() -> Preset:
    alpha = math.sqrt(2.0 / _ROBOT["k_v"])
    robots = {
        **_ROBOT,
        "x0": 1.0,  # 1 m from the goal as in fig4; Prop. 1 first brings it down to M_1 (the
        "y0": 0.5,  # x-axis) at (1, 0)
        "theta0": -math.pi / 2,  # at rest, heading theta_1
        "theta1": -math.pi / 2,  # theta_1 = -pi/2, theta_2 = pi/2 (Sec. IV): M_1 = M_2 = the x-axis
        "theta2": math.pi / 2,
        "sigma0": 1.0,
        "c_m": alpha,  # c_m = sqrt(2/k_v) (Sec. IV): the bound (15) is not > 0 for psi_o = 0
        "b": 220.0,  # fitted (docs/presets.md): the spec holds for b in [207.5, 230]; 220 puts
        #              the crossing of delta_o^2 near the middle (in log phi) of the 9th dwell interval
        "k_w": 100.0,  # omega_w = 10 rad/s, half of fig4's: "the v-dynamics (8) much faster than
        "b_w": 20.0,  # that of w (9)" (Sec. IV); critically damped
        "tau_d": 1.0,  # dwell [s]: the slower heading settles a half turn to 1e-3 within it
    }
    settings = {
        "dt": 1e-3,  # RK4 step [s]; the counts and times are the same for dt = 5e-4 and 2e-3
        "t_end": 15.0,  # 5 s past the 10th switch
        "supervisor": "dwell",  # as fig4
        "log_switches": 64,
        "switching": "grid",  # as fig4
    }
    return Preset("fig5", "Fig. 5: theta_1 = -pi/2, theta_2 = pi/2 (10 switches)", robots, settings)


def _rotating() -> Preset:
    robots = {
        **_fig5().robots,  # "with the same gains": fig5's robot, gains and start
        "omega_r": 2 * math.pi,  # one turn per second: no faster than fig5's own heading, whose
        #                          half-turn swings peak at pi*omega_w/e = 11.6 rad/s; slow next
        #                          to omega_v = 141 rad/s (docs/presets.md)
    }
    settings = {
        "dt": 1e-3,  # as fig5
        "t_end": 15.0,  # as fig5
        "supervisor": "rotating",  # theta_ref turns instead of switching (end of Sec. IV)
    }
    return Preset("rotating", "Rotating submanifold: theta_ref turns at 2 pi rad/s (fig5's gains)",
                  robots, settings)  # fmt: skip


def _fig6():
    from .team.presets import fig6  # Sec. V: a team, run by passwmr.simulate_team

    return fig6()


_BUILDERS = {"fig4": _fig4, "fig5": _fig5, "rotating": _rotating, "fig6": _fig6}


def names() -> list[str]:
    """The preset names, in the paper's order."""
    return list(_BUILDERS)


def get(name: str) -> Preset | TeamPreset:  # fig6 is a team preset
    """A fresh Preset (its dictionaries may be changed freely)."""
    try:
        return _BUILDERS[name]()
    except KeyError:
        raise InvalidInputError(f"no preset {name!r}; the presets are {', '.join(_BUILDERS)}") from None
