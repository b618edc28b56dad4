"""What a swept column may be: a fixed number, a distribution, or a grid axis.

A distribution maps a unit-interval number u in (0, 1) to a value by its inverse CDF (`ppf`),
so the same code serves pseudo-random, Sobol and Latin-hypercube designs. A grid axis is a list
of values; the sweep takes the product of every grid axis with the sampled part.

Numbers in a spec may be written as short expressions of `pi` ("pi/2", "pi - 0.05"), since the
angles of the paper are fractions of pi.
"""

from __future__ import annotations

import ast
import math
import operator
from dataclasses import dataclass

import numpy as np
from scipy.special import ndtri

from ..errors import InvalidInputError

DISTRIBUTIONS = ("uniform", "loguniform", "normal", "choice")
MAX_GRID = 10**6  # values of one grid axis or choice: each is written out in the canonical spec

_BINARY = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul, ast.Div: operator.truediv}
_UNARY = {ast.USub: operator.neg, ast.UAdd: operator.pos}
_NAMES = {"pi": math.pi, "nan": math.nan, "inf": math.inf}


def number(key: str, value) -> float:
    """A TOML number, or a string expression of numbers, pi, + - * / and parentheses."""
    if isinstance(value, bool):
        raise InvalidInputError(f"{key} = {value!r}: expected a number, got a boolean")
    if isinstance(value, (int, float)):
        try:
            return float(value)
        except OverflowError:  # an integer beyond any float
            raise InvalidInputError(
                f"{key}: an integer of {value.bit_length()} bits, too large for a number"
            ) from None
    if isinstance(value, str):
        try:
            return float(_evaluate(ast.parse(value, mode="eval").body))
        except (SyntaxError, ValueError, ZeroDivisionError, OverflowError, RecursionError) as exc:
            raise InvalidInputError(
                f'{key} = "{value}": not a number or an expression of pi ({exc})'
            ) from None
    raise InvalidInputError(f"{key} = {value!r}: expected a number, got {type(value).__name__}")


def _evaluate(node):
    if (
        isinstance(node, ast.Constant)
        and isinstance(node.value, (int, float))
        and not isinstance(node.value, bool)
    ):
        return node.value
    if isinstance(node, ast.Name) and node.id in _NAMES:
        return _NAMES[node.id]
    if isinstance(node, ast.BinOp) and type(node.op) in _BINARY:
        return _BINARY[type(node.op)](_evaluate(node.left), _evaluate(node.right))
    if isinstance(node, ast.UnaryOp) and type(node.op) in _UNARY:
        return _UNARY[type(node.op)](_evaluate(node.operand))
    raise ValueError(f"{ast.unparse(node)!r} is not allowed")


@dataclass(frozen=True)
class Fixed:
    value: float

    def canonical(self):
        return self.value


@dataclass(frozen=True)
class Grid:
    """A grid axis: the explicit values, and how they were written (for the canonical spec)."""

    values: tuple[float, ...]
    spacing: str | None = None  # None: an explicit list; "linear" or "log": generated
    low: float = math.nan
    high: float = math.nan
    num: int = 0

    def canonical(self):
        if self.spacing is None:
            return {"grid": list(self.values)}
        return {"grid": self.spacing, "low": self.low, "high": self.high, "num": self.num}


@dataclass(frozen=True)
class Distribution:
    """uniform(low, high), loguniform(low, high), normal(mean, std) or choice(values)."""

    dist: str
    a: float = math.nan  # low or mean
    b: float = math.nan  # high or std
    values: tuple[float, ...] = ()

    def ppf(self, u: np.ndarray) -> np.ndarray:
        """The inverse CDF at u in (0, 1)."""
        if self.dist == "uniform":
            return self.a + u * (self.b - self.a)
        if self.dist == "loguniform":
            return np.exp(math.log(self.a) + u * (math.log(self.b) - math.log(self.a)))
        if self.dist == "normal":
            return self.a + self.b * ndtri(u)
        index = np.minimum((u * len(self.values)).astype(np.int64), len(self.values) - 1)
        return np.asarray(self.values, dtype=np.float64)[index]

    def canonical(self):
        if self.dist == "choice":
            return {"dist": "choice", "values": list(self.values)}
        names = ("mean", "std") if self.dist == "normal" else ("low", "high")
        return {"dist": self.dist, names[0]: self.a, names[1]: self.b}


Entry = Fixed | Grid | Distribution

_KEYS = {
    "uniform": ("low", "high"),
    "loguniform": ("low", "high"),
    "normal": ("mean", "std"),
    "choice": ("values",),
}


def parse_entry(key: str, value) -> Entry:
    """One `[params]` or `[initial]` entry; `key` is its dotted name, used in every message."""
    if not isinstance(value, dict):
        return Fixed(number(key, value))
    if "dist" in value and "grid" in value:
        raise InvalidInputError(f"{key}: give dist or grid, not both")
    if "grid" in value:
        return _parse_grid(key, value)
    if "dist" not in value:
        raise InvalidInputError(
            f"{key}: a table needs dist = one of {', '.join(DISTRIBUTIONS)}, or grid = [values]"
        )
    dist = value["dist"]
    if not isinstance(dist, str) or dist not in _KEYS:
        raise InvalidInputError(
            f"{key}.dist = {_quote(dist)}: unknown distribution; use one of {', '.join(DISTRIBUTIONS)}"
            " (or grid = [values])"
        )
    _refuse_unknown(key, value, ("dist", *_KEYS[dist]), f'dist = "{dist}"')
    missing = [k for k in _KEYS[dist] if k not in value]
    if missing:
        raise InvalidInputError(
            f'{key}.{missing[0]}: missing; dist = "{dist}" takes {", ".join(_KEYS[dist])}'
        )
    if dist == "choice":
        return Distribution("choice", values=_number_list(f"{key}.values", value["values"]))
    first, second = _KEYS[dist]
    a, b = number(f"{key}.{first}", value[first]), number(f"{key}.{second}", value[second])
    for name, x in ((first, a), (second, b)):
        if not math.isfinite(x):
            raise InvalidInputError(f"{key}.{name} = {x}: must be finite")
    if dist == "normal":
        if b < 0:
            raise InvalidInputError(f"{key}.std = {b:g}: a scale must be >= 0")
        return Distribution("normal", a, b)
    if a > b:
        raise InvalidInputError(f"{key}.low = {a:g} > high = {b:g}")
    if dist == "loguniform" and a <= 0:
        raise InvalidInputError(f"{key}.low = {a:g}: loguniform needs low > 0")
    return Distribution(dist, a, b)


def _parse_grid(key: str, value: dict) -> Grid:
    spacing = value["grid"]
    if isinstance(spacing, list):
        _refuse_unknown(key, value, ("grid",), "grid = [values]")
        return Grid(_number_list(f"{key}.grid", spacing))
    if spacing not in ("linear", "log"):
        raise InvalidInputError(
            f"{key}.grid = {_quote(spacing)}: expected a list of values,"
            ' or "linear" or "log" with low, high, num'
        )
    _refuse_unknown(key, value, ("grid", "low", "high", "num"), f'grid = "{spacing}"')
    for k in ("low", "high", "num"):
        if k not in value:
            raise InvalidInputError(f'{key}.{k}: missing; grid = "{spacing}" takes low, high, num')
    low, high = number(f"{key}.low", value["low"]), number(f"{key}.high", value["high"])
    num = value["num"]
    if isinstance(num, bool) or not isinstance(num, int) or num < 1:
        raise InvalidInputError(f"{key}.num = {num!r}: must be an integer >= 1")
    if num > MAX_GRID:
        raise InvalidInputError(f"{key}.num = {num}: at most {MAX_GRID:,} values on one axis")
    if not (math.isfinite(low) and math.isfinite(high)):
        raise InvalidInputError(f"{key}: low = {low}, high = {high}: must be finite")
    if low > high:
        raise InvalidInputError(f"{key}.low = {low:g} > high = {high:g}")
    if spacing == "log":
        if low <= 0:
            raise InvalidInputError(f'{key}.low = {low:g}: grid = "log" needs low > 0')
        values = np.geomspace(low, high, num)
    else:
        values = np.linspace(low, high, num)
    return Grid(tuple(float(v) for v in values), spacing, low, high, num)


def _number_list(key: str, values) -> tuple[float, ...]:
    if not isinstance(values, list) or not values:
        raise InvalidInputError(f"{key} = {values!r}: expected a non-empty list of numbers")
    if len(values) > MAX_GRID:
        raise InvalidInputError(f"{key}: {len(values):,} values, more than {MAX_GRID:,}")
    return tuple(number(f"{key}[{i}]", v) for i, v in enumerate(values))


def _quote(value) -> str:
    return f'"{value}"' if isinstance(value, str) else repr(value)


def _refuse_unknown(key: str, table: dict, allowed: tuple[str, ...], kind: str) -> None:
    for k in table:
        if k not in allowed:
            raise InvalidInputError(f"{key}.{k}: unknown key; {kind} takes {', '.join(allowed)}")
