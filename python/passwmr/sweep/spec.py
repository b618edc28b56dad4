"""A sweep specification: TOML in, a validated `Spec` out, and back to canonical TOML.

Everything that can be checked without simulating is checked here, before anything runs, and
every message names the spec key. Values the Rust core must accept (gains > 0, sigma0 in {1, 2},
a positive bound (15) under the theorem supervisor, an obstacle inside the world, ...) are checked
by running the design through the core for one step (`runner.validate`), so the core stays the one
place those rules live.

Arms: every robot of a parameter set and replicate is run once per arm, an `Arm(supervisor,
decouple, controller)`. The switching law runs every (supervisor, decouple) pair of the lists
`sweep.supervisor` and `sweep.decouple`; the baseline (`controller = "polar"`) runs no supervisor
and always cancels the Coriolis terms with its estimates, so it adds one arm, whatever those lists
hold, recorded as supervisor "none", decouple true. `controller = ["switching", "polar"]` thus gives
len(supervisor) * len(decouple) + 1 arms, in the order listed.

A [params] value may be an expression of other columns, `noise_y = "noise_x"` or
`d_hat = "0.5 * d"` (numbers, pi, + - * / and parentheses): a `Derived` column, computed per robot
from the columns it names once they are drawn, so two columns can move together along one axis.
It may name [params] and [initial] columns that are not themselves derived.

`[world]` (obstacles = [[x, y, r], ...], radius, center, kappa) runs every arm in that sphere world
(passwmr.SphereWorld; docs/semantics.md, "Obstacles"); it is part of the canonical spec, so a
directory holding the sweep in another world is refused.

`sweep.switching` ("grid", the default, or "event") is simulate's `switching` for every arm.
"""

from __future__ import annotations

import ast
import math
import operator
from dataclasses import dataclass, replace
from pathlib import Path
from typing import NamedTuple

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

import numpy as np

from .. import _core
from .._robots import COLUMNS, REQUIRED
from .._simulate import MAX_STEPS
from .._world import SphereWorld
from ..errors import InvalidInputError
from .distributions import Distribution, Entry, Fixed, Grid, number, parse_entry

METHODS = ("random", "sobol", "lhs", "grid")
SUPERVISORS = tuple(_core.SUPERVISORS)  # the names, listed once by the core
CONTROLLERS = tuple(_core.CONTROLLERS)
SWITCHINGS = ("event", "grid")  # simulate's `switching`: located instants, or the step grid
NO_SUPERVISOR = "none"  # the supervisor column of a baseline arm
POSITION = ("radius", "bearing")  # polar initial position about (x_d, y_d)
INITIAL = ("x0", "y0", "theta0", "v0", "w0", "sigma0", *POSITION)
PARAMS = (*COLUMNS, *POSITION)
TABLES = ("sweep", "params", "initial", "bounds", "plot", "world", "run")
SWEEP_KEYS = (
    "name", "description", "samples", "replicates", "method", "seed", "supervisor", "decouple",
    "controller", "dt", "t_end", "log_switches", "switching",
)  # fmt: skip
BOUNDS_KEYS = ("factor", "theta_tol")
WORLD_KEYS = ("obstacles", "radius", "center", "kappa")


@dataclass(frozen=True)
class Derived:
    """A [params] column computed from other columns: `expression` over `names`."""

    expression: str
    names: tuple[str, ...]

    def canonical(self):
        return self.expression

    def evaluate(self, columns: dict) -> np.ndarray:
        tree = ast.parse(self.expression, mode="eval").body
        return np.asarray(_evaluate(tree, {**columns, **_CONSTANTS}), dtype=np.float64)


_BINARY = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul, ast.Div: operator.truediv}
_UNARY = {ast.USub: operator.neg, ast.UAdd: operator.pos}
_CONSTANTS = {"pi": math.pi}


def _evaluate(node, names: dict):
    if isinstance(node, ast.Constant):
        return float(node.value)
    if isinstance(node, ast.Name):
        return names[node.id]
    if isinstance(node, ast.BinOp):
        return _BINARY[type(node.op)](_evaluate(node.left, names), _evaluate(node.right, names))
    return _UNARY[type(node.op)](_evaluate(node.operand, names))


def _derived(key: str, value) -> Derived | None:
    """A Derived entry if `value` is an expression naming a column, else None (parse_entry's case)."""
    if not isinstance(value, str):
        return None
    try:
        tree = ast.parse(value, mode="eval").body
    except SyntaxError:
        return None
    names = tuple(sorted({n.id for n in ast.walk(tree) if isinstance(n, ast.Name)} - set(_CONSTANTS)))
    if not any(n in PARAMS for n in names):
        return None
    for node in ast.walk(tree):
        ok = (
            isinstance(node, (ast.Expression, ast.Name, ast.Load, ast.operator, ast.unaryop))
            or (isinstance(node, ast.Constant) and type(node.value) in (int, float))
            or (isinstance(node, ast.BinOp) and type(node.op) in _BINARY)
            or (isinstance(node, ast.UnaryOp) and type(node.op) in _UNARY)
        )
        if not ok:
            raise InvalidInputError(
                f'{key} = "{value}": {ast.unparse(node)!r} is not allowed; an expression of columns takes'
                " numbers, pi, + - * / and parentheses"
            )
    unknown = [n for n in names if n not in PARAMS]
    if unknown:
        raise InvalidInputError(f'{key} = "{value}": {unknown[0]!r} is not a column')
    return Derived(value, names)


class Arm(NamedTuple):
    """What one arm runs: the supervisor ("none" for the baseline), decoupling, and the controller."""

    supervisor: str
    decouple: bool
    controller: str


@dataclass(frozen=True)
class Spec:
    """A validated sweep. `params` vary per parameter set, `initial` per replicate."""

    name: str
    samples: int
    replicates: int
    method: str
    seed: int
    supervisors: tuple[str, ...]
    decouples: tuple[bool, ...]
    dt: float
    t_end: float
    log_switches: int
    params: dict[str, Entry | Derived]
    initial: dict[str, Entry]
    description: str = ""
    factor: float = 10.0  # reads c_m delta_o >> delta_m as c_m delta_o >= factor * delta_m
    theta_tol: float = 0.01  # |theta - theta1| at t_end below which the orientation has settled
    heatmap: tuple[str, str] | None = None
    controllers: tuple[str, ...] = ("switching",)
    world: SphereWorld | None = None
    switching: str = "grid"

    @property
    def sampled(self) -> list[tuple[str, Distribution]]:
        """The dimensions of the sampled design, in the fixed order of PARAMS."""
        return [(k, e) for k, e in self.params.items() if isinstance(e, Distribution)]

    @property
    def grid_axes(self) -> list[tuple[str, Grid]]:
        return [(k, e) for k, e in self.params.items() if isinstance(e, Grid)]

    @property
    def arm_settings(self) -> list[Arm]:
        """The arms run on the same robots, in the order listed (module docstring)."""
        out = []
        for controller in self.controllers:
            if controller == "polar":
                out.append(Arm(NO_SUPERVISOR, True, controller))
            else:
                out.extend(Arm(s, d, controller) for s in self.supervisors for d in self.decouples)
        return out

    @property
    def arms(self) -> list[tuple[str, bool]]:
        """(supervisor, decouple) of each arm (`arm_settings` adds the controller)."""
        return [(a.supervisor, a.decouple) for a in self.arm_settings]

    def arm_name(self, arm: int) -> str:
        """A short label of one arm that tells it from the others of this sweep."""
        a = self.arm_settings[arm]
        if a.controller == "polar":
            return "polar baseline"
        name = a.supervisor
        if len(self.decouples) > 1:
            name += f", decouple {str(a.decouple).lower()}"
        return f"switching, {name}" if len(self.controllers) > 1 else name

    def settings(self, arm: int) -> dict:
        """The keyword arguments of `passwmr.simulate` for the robots of one arm."""
        a = self.arm_settings[arm]
        return {
            "dt": self.dt,
            "t_end": self.t_end,
            # the baseline runs no supervisor; the core ignores the one passed
            "supervisor": "dwell" if a.controller == "polar" else a.supervisor,
            "decouple": a.decouple,
            "controller": a.controller,
            "world": self.world,
            "switching": self.switching,
        }

    @property
    def n_grid(self) -> int:
        return math.prod(len(g.values) for _, g in self.grid_axes)

    @property
    def n_sets(self) -> int:
        """Parameter sets: every draw of the sampled part at every grid point."""
        return self.samples * self.n_grid

    @property
    def n_robots(self) -> int:
        return self.n_sets * self.replicates * len(self.arms)

    @property
    def varied(self) -> list[str]:
        """Columns that change across robots: grid axes, sampled params, then initial conditions."""
        return (
            [k for k, _ in self.grid_axes]
            + [k for k, _ in self.sampled]
            + [k for k, e in self.initial.items() if not isinstance(e, Fixed)]
        )

    def notes(self) -> list[str]:
        out = []
        if self.method == "sobol" and self.samples & (self.samples - 1):
            out.append(f"sweep.samples = {self.samples}: Sobol' points balance best for a power of 2")
        return out

    def canonical(self) -> dict:
        """The spec as plain TOML data with every default explicit; equal specs give equal dicts."""
        sweep = {
            "name": self.name, "description": self.description, "samples": self.samples,
            "replicates": self.replicates, "method": self.method, "seed": self.seed,
            "supervisor": list(self.supervisors), "decouple": list(self.decouples),
            "controller": list(self.controllers), "dt": self.dt, "t_end": self.t_end,
            "log_switches": self.log_switches, "switching": self.switching,
        }  # fmt: skip
        out = {
            "sweep": sweep,
            "params": {k: e.canonical() for k, e in self.params.items()},
            "initial": {k: e.canonical() for k, e in self.initial.items()},
        }
        if self.world is not None:
            w = self.world
            out["world"] = {
                "obstacles": [list(o) for o in w.obstacles], "radius": w.radius, "center": list(w.center),
                "kappa": w.kappa,
            }  # fmt: skip
        out["bounds"] = {"factor": self.factor, "theta_tol": self.theta_tol}
        if self.heatmap is not None:
            out["plot"] = {"heatmap": list(self.heatmap)}
        return out

    def to_toml(self, run: dict | None = None) -> str:
        data = self.canonical()
        if run:
            data["run"] = run
        return dumps(data)


def read_file(path: str | Path) -> tuple[str, str]:
    """A spec file's text and the default `sweep.name` (the file's stem); an unreadable file is refused."""
    path = Path(path)
    try:
        return path.read_text(), path.stem
    except OSError as exc:
        raise InvalidInputError(f"{path}: cannot read the spec ({exc.strerror})") from None


def is_team_spec(text: str | dict) -> bool:
    """Whether TOML text (or parsed data) is a team spec (team_spec.py): it has a [team] table."""
    if isinstance(text, dict):
        return "team" in text
    try:
        return "team" in tomllib.loads(text)
    except tomllib.TOMLDecodeError:
        return False  # let the parser say what is wrong


def parse_file(path: str | Path) -> Spec:
    """Read and validate a spec file; `sweep.name` defaults to the file's stem."""
    text, name = read_file(path)
    return parse(text, default_name=name)


def _check_rotating(spec: Spec) -> None:
    """The rotating supervisor turns at the robots' omega_r: the spec must give it."""
    if "rotating" in spec.supervisors and "switching" in spec.controllers and "omega_r" not in spec.params:
        raise InvalidInputError(
            'sweep.supervisor = "rotating": needs params.omega_r, the turning rate of theta_ref [rad/s]'
            " (a value or a distribution, either sign, not 0)",
            column="omega_r",
        )


def parse(text: str, *, default_name: str = "sweep") -> Spec:
    """Validate TOML text (or an already parsed dict) into a Spec."""
    if isinstance(text, dict):
        data = text
    else:
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise InvalidInputError(f"spec: not valid TOML ({exc})") from None
    for table, value in data.items():
        if table not in TABLES:
            raise InvalidInputError(f"{table}: unknown table; the tables are {', '.join(TABLES[:-1])}")
        if not isinstance(value, dict):
            raise InvalidInputError(f"{table}: expected a table [{table}]")
    if "sweep" not in data:
        raise InvalidInputError("sweep: missing table [sweep]")
    sweep = data["sweep"]
    _refuse_unknown("sweep", sweep, SWEEP_KEYS)
    method = _choice("sweep.method", sweep.get("method", "random"), METHODS)
    samples = _integer("sweep.samples", sweep.get("samples", 1), 1)
    params = _entries("params", data.get("params", {}), PARAMS)
    initial = _entries("initial", data.get("initial", {}), INITIAL)
    _check_columns(params, initial)
    _check_method(method, samples, params)

    bounds = data.get("bounds", {})
    _refuse_unknown("bounds", bounds, BOUNDS_KEYS)
    factor = _positive("bounds.factor", bounds.get("factor", 10.0), strict=False)
    theta_tol = _positive("bounds.theta_tol", bounds.get("theta_tol", 0.01))
    dt = _positive("sweep.dt", sweep.get("dt", 1e-3))
    t_end = _positive("sweep.t_end", sweep.get("t_end", 30.0))
    _check_steps(dt, t_end)
    spec = Spec(
        name=_string("sweep.name", sweep.get("name", default_name)),
        description=_string("sweep.description", sweep.get("description", "")),
        samples=samples,
        replicates=_integer("sweep.replicates", sweep.get("replicates", 1), 1),
        method=method,
        seed=_integer("sweep.seed", sweep.get("seed", 0), 0, 2**63 - 1),
        supervisors=tuple(
            _choice("sweep.supervisor", s, SUPERVISORS) for s in _listed(sweep, "supervisor", "theorem")
        ),
        decouples=tuple(_boolean("sweep.decouple", d) for d in _listed(sweep, "decouple", True)),
        controllers=tuple(
            _choice("sweep.controller", c, CONTROLLERS) for c in _listed(sweep, "controller", "switching")
        ),
        world=_world(data["world"]) if "world" in data else None,
        switching=_choice("sweep.switching", sweep.get("switching", "grid"), SWITCHINGS),
        dt=dt,
        t_end=t_end,
        log_switches=_integer("sweep.log_switches", sweep.get("log_switches", 64), 0, 2**63 - 1),
        params=params,
        initial=initial,
        factor=factor,
        theta_tol=theta_tol,
    )
    _check_size(spec)
    _check_rotating(spec)
    heatmap = _heatmap(data.get("plot", {}), spec)
    return replace(spec, heatmap=heatmap)


MAX_ROBOTS = 2**53  # robot ids are noise seeds, which the core takes below 2^53
MAX_LHS = 1 << 22  # the Latin hypercube is built whole, samples x dimensions floats


def _check_size(spec: Spec) -> None:
    if spec.n_robots >= MAX_ROBOTS:
        raise InvalidInputError(
            f"sweep.samples = {spec.samples}: {spec.n_robots:.3g} robots, more than the 2^53 a sweep numbers"
        )
    if spec.method == "lhs" and spec.samples > MAX_LHS:
        raise InvalidInputError(
            f'sweep.samples = {spec.samples}: method = "lhs" builds its whole design in memory, at most'
            f' {MAX_LHS:,} samples; use "sobol" or "random"'
        )
    radius = spec.params.get("radius") or spec.initial.get("radius")
    if radius is not None and not isinstance(radius, Derived):
        where = "params" if "radius" in spec.params else "initial"
        if isinstance(radius, Distribution) and radius.dist == "normal" and radius.b > 0:
            raise InvalidInputError(
                f'{where}.radius: dist = "normal" can draw a radius < 0; use uniform or loguniform'
            )
        values = {
            Fixed: lambda e: (e.value,), Grid: lambda e: e.values,
            Distribution: lambda e: e.values if e.dist == "choice" else (e.a,),
        }[type(radius)](radius)  # fmt: skip
        low = min(values)
        if not low >= 0:
            raise InvalidInputError(f"{where}.radius = {low:g}: a distance to the goal must be >= 0")


def _check_steps(dt: float, t_end: float) -> None:
    """A whole number of steps, at least one and at most MAX_STEPS: the run ends at n_steps * dt,
    which must be t_end (to rounding), not somewhere past it."""
    steps = t_end / dt
    if not steps < MAX_STEPS + 0.5:
        raise InvalidInputError(
            f"sweep.t_end = {t_end:g}: {steps:.3g} steps of dt = {dt:g} per robot, more than the limit of"
            f" {MAX_STEPS:.0e} (docs/semantics.md, Limits of a run)"
        )
    n = math.floor(steps + 0.5)
    if n < 1:
        raise InvalidInputError(f"sweep.t_end = {t_end:g}: less than one step of dt = {dt:g}")
    if abs(n * dt - t_end) > 1e-9 * t_end:
        raise InvalidInputError(
            f"sweep.t_end = {t_end:g}: not a whole number of steps of dt = {dt:g} ({steps:.6g}); a run"
            f" would end at {n} * dt = {n * dt:.12g}: give t_end = {n * dt:.12g}"
        )


def differences(stored: dict, given: dict) -> list[str]:
    """The dotted keys where two canonical specs differ (the [plot] table is presentation only)."""
    a, b = (
        _flatten({k: v for k, v in stored.items() if k != "plot"}),
        _flatten({k: v for k, v in given.items() if k != "plot"}),
    )
    out = []
    for key in sorted(set(a) | set(b)):
        if _show(a.get(key, _ABSENT)) != _show(b.get(key, _ABSENT)):  # as written: NaN equals NaN
            out.append(f"{key} = {_show(a.get(key, _ABSENT))} there, {_show(b.get(key, _ABSENT))} here")
    return out


_ABSENT = object()


def _show(value) -> str:
    return "(absent)" if value is _ABSENT else _say(value)


def _flatten(data: dict, prefix: str = "") -> dict:
    out = {}
    for k, v in data.items():
        if isinstance(v, dict):
            out.update(_flatten(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


def _entries(table: str, data: dict, allowed: tuple[str, ...]) -> dict[str, Entry]:
    for key in data:
        if key not in allowed:
            hint = (
                "put it in [params]"
                if table == "initial" and key in PARAMS
                else f"the columns are {', '.join(allowed)}"
            )
            raise InvalidInputError(f"{table}.{key}: unknown column; {hint}")
    entries: dict[str, Entry | Derived] = {}
    for key in allowed:
        if key in data:
            derived = _derived(f"{table}.{key}", data[key])
            if derived is not None and table == "initial":
                raise InvalidInputError(
                    f"initial.{key} = {_say(data[key])}: an expression of columns belongs in [params]"
                )
            entries[key] = derived or parse_entry(f"{table}.{key}", data[key])
    if table == "initial":
        for key, entry in entries.items():
            if isinstance(entry, Grid):
                raise InvalidInputError(
                    f"initial.{key}: a grid axis belongs in [params]; initial conditions are drawn"
                    " per replicate"
                )
    return entries


def _check_columns(params: dict, initial: dict) -> None:
    both = [k for k in params if k in initial]
    if both:
        raise InvalidInputError(f"initial.{both[0]}: also given in [params]; give each column once")
    given = set(params) | set(initial)
    for key, entry in params.items():
        if isinstance(entry, Derived):
            for name in entry.names:
                if name not in given:
                    raise InvalidInputError(
                        f'params.{key} = "{entry.expression}": {name} is not given in [params] or [initial]'
                    )
                if isinstance(params.get(name), Derived):
                    raise InvalidInputError(
                        f'params.{key} = "{entry.expression}": {name} is itself an expression; name drawn'
                        " or fixed columns only"
                    )
    polar = [k for k in POSITION if k in given]
    cartesian = [k for k in ("x0", "y0") if k in given]
    if polar and cartesian:
        raise InvalidInputError(
            f"initial.{polar[0]}: give the initial position by x0 and y0 or by radius and bearing, not both"
        )
    if polar and len(polar) == 1:
        missing = "bearing" if polar[0] == "radius" else "radius"
        raise InvalidInputError(f"initial.{missing}: missing; {polar[0]} needs {missing}")
    for col in REQUIRED:
        if col not in given and not (polar and col in ("x0", "y0")):
            how = "x0 and y0, or radius and bearing" if col in ("x0", "y0") else col
            raise InvalidInputError(f"initial.{col}: missing; give {how}")


def _check_method(method: str, samples: int, params: dict) -> None:
    if method != "grid":
        return
    for key, entry in params.items():
        if isinstance(entry, Distribution):
            raise InvalidInputError(
                f'params.{key}: method = "grid" takes numbers and grid axes only, not dist = "{entry.dist}"'
            )
    if samples != 1:
        raise InvalidInputError(
            f'sweep.samples = {samples}: method = "grid" has no sampled part; the grid axes set the size'
        )


def _world(table: dict) -> SphereWorld:
    """The [world] table's shape and numbers; the core checks the geometry (runner.validate)."""
    _refuse_unknown("world", table, WORLD_KEYS)
    default = SphereWorld()
    obstacles = table.get("obstacles", [])
    if not isinstance(obstacles, list):
        raise InvalidInputError(f"world.obstacles = {obstacles!r}: expected a list of [x, y, r]")
    parsed = []
    for i, o in enumerate(obstacles):
        if not (isinstance(o, list) and len(o) == 3):
            raise InvalidInputError(f"world.obstacles[{i}] = {o!r}: expected [x, y, r]")
        parsed.append(tuple(_finite(f"world.obstacles[{i}][{j}]", v) for j, v in enumerate(o)))
    center = table.get("center", list(default.center))
    if not (isinstance(center, list) and len(center) == 2):
        raise InvalidInputError(f"world.center = {center!r}: expected [x, y]")
    return SphereWorld(
        obstacles=tuple(parsed),
        radius=_finite("world.radius", table.get("radius", default.radius)),
        center=tuple(_finite(f"world.center[{j}]", v) for j, v in enumerate(center)),
        kappa=_finite("world.kappa", table.get("kappa", default.kappa)),
    )


def _finite(key: str, value) -> float:
    x = number(key, value)
    if not math.isfinite(x):
        raise InvalidInputError(f"{key} = {x}: must be finite")
    return x


def _heatmap(plot: dict, spec: Spec) -> tuple[str, str] | None:
    _refuse_unknown("plot", plot, ("heatmap",))
    if "heatmap" not in plot:
        return tuple(spec.varied[:2]) if len(spec.varied) >= 2 else None
    axes = plot["heatmap"]
    if not (isinstance(axes, list) and len(axes) == 2 and all(isinstance(a, str) for a in axes)):
        raise InvalidInputError(f"plot.heatmap = {_say(axes)}: expected two column names")
    for a in axes:
        if a not in spec.varied:
            raise InvalidInputError(
                f"plot.heatmap: {_say(a)} is not a swept column;"
                f" the swept ones are {', '.join(spec.varied) or 'none'}"
            )
    if axes[0] == axes[1]:
        raise InvalidInputError(f"plot.heatmap: the two axes are both {axes[0]!r}")
    return tuple(axes)


def _refuse_unknown(table: str, data: dict, allowed: tuple[str, ...]) -> None:
    for key in data:
        if key not in allowed:
            raise InvalidInputError(f"{table}.{key}: unknown key; [{table}] takes {', '.join(allowed)}")


def _listed(sweep: dict, key: str, default) -> list:
    value = sweep.get(key, default)
    values = value if isinstance(value, list) else [value]
    if not values:
        raise InvalidInputError(f"sweep.{key} = []: give at least one")
    if len({_say(v) for v in values}) != len(values):
        raise InvalidInputError(f"sweep.{key} = {_say(values)}: listed twice")
    return values


def _integer(key: str, value, low: int, high: int | None = None) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise InvalidInputError(f"{key} = {_say(value)}: expected an integer")
    if value < low:
        raise InvalidInputError(f"{key} = {value}: must be >= {low}")
    if high is not None and value > high:
        raise InvalidInputError(f"{key} = {value:.4g}: must be <= {high}")
    return value


def _positive(key: str, value, *, strict: bool = True) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InvalidInputError(f"{key} = {_say(value)}: expected a number")
    value = float(value)
    if not math.isfinite(value) or value < 0 or (strict and value == 0):
        raise InvalidInputError(f"{key} = {value:g}: must be finite and {'>' if strict else '>='} 0")
    return value


def _choice(key: str, value, allowed: tuple[str, ...]) -> str:
    if value not in allowed:
        raise InvalidInputError(f"{key} = {_say(value)}: expected one of {', '.join(allowed)}")
    return value


def _boolean(key: str, value) -> bool:
    if not isinstance(value, bool):
        raise InvalidInputError(f"{key} = {_say(value)}: expected true or false")
    return value


def _string(key: str, value) -> str:
    if not isinstance(value, str):
        raise InvalidInputError(f"{key} = {_say(value)}: expected a string")
    return value


def dumps(data: dict) -> str:
    """TOML for the plain data of `Spec.canonical` (tables of scalars, lists and inline tables)."""
    lines = []
    for table, entries in data.items():
        lines.append(f"[{table}]")
        lines.extend(f"{_key(k)} = {_value(v)}" for k, v in entries.items())
        lines.append("")
    return "\n".join(lines)


def _key(key: str) -> str:
    return key if key.isascii() and key.replace("_", "").isalnum() else _value(key)


_ESCAPES = {"\\": "\\\\", '"': '\\"', "\b": "\\b", "\t": "\\t", "\n": "\\n", "\f": "\\f", "\r": "\\r"}


def _control(c: str) -> bool:
    """What a TOML basic string cannot hold as it is: U+0000-U+001F and U+007F."""
    return ord(c) < 0x20 or ord(c) == 0x7F


def _say(value) -> str:
    """A value as TOML for a message, or its repr where TOML has no form for it (a date, None)."""
    if hasattr(value, "isoformat"):  # a TOML date or time
        return value.isoformat()
    try:
        return _value(value)
    except TypeError:
        return repr(value)


def _value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, str):
        escaped = (_ESCAPES.get(c) or (f"\\u{ord(c):04X}" if _control(c) else c) for c in value)
        return '"' + "".join(escaped) + '"'
    if isinstance(value, list):
        return "[" + ", ".join(_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{_key(k)} = {_value(v)}" for k, v in value.items()) + " }"
    raise TypeError(f"cannot write {type(value).__name__} as TOML")
