"""The `robots` table: its columns, their defaults, and the conversion to float64 columns.

The columns are the core's (`_core.COLUMNS`, from rust/core/src/columns.rs), never listed here.
Both the Rust core and the reference integrator take the same dictionary of equal-length
float64 arrays that `to_columns` builds; what the values must satisfy is checked by the core.
"""

from __future__ import annotations

from collections.abc import Collection, Mapping
from types import MappingProxyType
from typing import NamedTuple

import numpy as np

from . import _core
from .errors import InvalidInputError


class Column(NamedTuple):
    """One input column of the core's registry (rust/core/src/columns.rs)."""

    name: str
    default: float | None  # None: every robot must give it
    unit: str
    rule: str  # what every value must satisfy, as the core checks it
    doc: str


# The core's table, the one list of the columns: their order, defaults, rules, units and docs.
COLUMNS: Mapping[str, Column] = MappingProxyType({c[0]: Column(*c) for c in _core.COLUMNS})
REQUIRED: tuple[str, ...] = tuple(name for name, c in COLUMNS.items() if c.default is None)
# c_m = NaN means "use the bound (15)"; the robustness options are off at their defaults.
DEFAULTS: Mapping[str, float] = MappingProxyType(
    {name: c.default for name, c in COLUMNS.items() if c.default is not None}
)


def read_table(robots, columns: Collection[str], required: tuple[str, ...]) -> tuple[dict, int]:
    """The given columns of a DataFrame or mapping as float64 arrays (0-d for a scalar), and the
    common length n; unknown or missing columns, non-numbers and unequal lengths are refused."""
    if hasattr(robots, "to_dict") and hasattr(robots, "columns"):  # a pandas DataFrame
        items = {str(c): robots[c].to_numpy() for c in robots.columns}
    elif isinstance(robots, Mapping):
        items = {str(k): v for k, v in robots.items()}
    else:
        raise InvalidInputError(
            f"robots: expected a DataFrame or a mapping of column to values, got {type(robots).__name__}"
        )
    unknown = sorted(set(items) - set(columns))
    if unknown:
        known = ", ".join(columns)
        raise InvalidInputError(
            f"robots: unknown column {unknown[0]!r}; the columns are {known}",
            column=unknown[0], reason=f"unknown column; the columns are {known}",
        )  # fmt: skip
    missing = [c for c in required if c not in items]
    if missing:
        raise InvalidInputError(
            f"robots: required column {missing[0]!r} is missing",
            column=missing[0],
            reason="required column is missing",
        )

    arrays: dict[str, np.ndarray] = {}
    for name, value in items.items():
        arr = _numbers(name, value)
        if arr.ndim > 1:
            raise InvalidInputError(f"{name}: expected a scalar or a 1-D array, got shape {arr.shape}")
        arrays[name] = arr

    lengths = {name: arr.shape[0] for name, arr in arrays.items() if arr.ndim == 1}
    n = max(lengths.values(), default=1)
    for name, length in lengths.items():
        if length != n:
            longest = max(lengths, key=lengths.get)
            raise InvalidInputError(
                f"{name}: has {length} values but {longest} has {n}; arrays must have one length"
            )
    if n == 0:
        raise InvalidInputError("robots: no robots (every array is empty)")
    return arrays, n


def _numbers(name: str, value) -> np.ndarray:
    """One column as float64; strings (even "1.5"), complex numbers, dates and times are refused
    rather than converted, since each conversion would silently change what was meant."""
    if isinstance(value, (str, bytes)):
        raise InvalidInputError(f"{name} = {value!r}: expected a number, got a string")
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"{name}: not numeric ({exc})") from None
    kind = raw.dtype.kind
    if kind == "O":  # a list or object column: look at what it holds
        for item in raw.ravel():
            if isinstance(item, (str, bytes)):
                raise InvalidInputError(f"{name}: holds the string {item!r}; expected numbers")
            if isinstance(item, complex):
                raise InvalidInputError(f"{name}: holds the complex number {item!r}; expected real numbers")
    elif kind in "USV":
        raise InvalidInputError(f"{name}: holds strings ({raw.dtype}); expected numbers")
    elif kind == "c":
        raise InvalidInputError(f"{name}: holds complex numbers ({raw.dtype}); expected real numbers")
    elif kind in "Mm":
        raise InvalidInputError(f"{name}: holds dates or times ({raw.dtype}); expected numbers")
    try:
        return raw.astype(np.float64, copy=False)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"{name}: not numeric ({exc})") from None


def to_columns(robots, *, compact: bool = False) -> dict[str, np.ndarray]:
    """Every column of COLUMNS as a contiguous float64 array of one common length n.

    With `compact`, a default or a scalar stays an array of one value, which the core reads as
    the value of every robot: a batch of a million robots does not carry 30 constant columns.
    A caller's contiguous float64 array is passed on as it is (not copied), and a default is a
    shared read-only array: what receives the columns must not write into them.
    """
    arrays, n = read_table(robots, COLUMNS, REQUIRED)
    columns = {}
    for name in COLUMNS:
        value = arrays.get(name)
        if value is None:  # a default: one shared read-only array of one value
            value = _DEFAULT_ARRAYS[name]
        elif value.ndim == 0:
            value = value.reshape(1)
        if value.shape[0] == n and value.flags.c_contiguous:
            columns[name] = value
        elif compact and value.shape[0] == 1:
            columns[name] = value
        else:
            columns[name] = np.full(n, value[0]) if value.shape[0] == 1 else np.ascontiguousarray(value)
    return columns


def _one_value(x: float) -> np.ndarray:
    # over an immutable bytes object: the array cannot be made writeable again
    return np.frombuffer(np.float64(x).tobytes(), dtype=np.float64)


_DEFAULT_ARRAYS = {name: _one_value(value) for name, value in DEFAULTS.items()}
