"""Claims: the numbers a study's README states, as expressions over its dataset, recomputed.

A study folder sweeps/<study>/ holds README.md and claims.toml; its spec is sweeps/<study>.toml.
claims.toml is a list of claims (docs/claims.md):

    readme = "../obstacles/README.md"      # optional, before the tables: where the numbers are
                                           # written (a side run's are in its parent's README)
    [[claim]]
    name = "dwell 0.05: premise_all"
    expr = "mean(premise_all, where = tau_d == 0.05)"
    stated = "3.9 %"                       # as the README writes it: the rounding is read from it
    quote = "| 0.05 | 3.9 % |"             # optional: a README fragment that must contain it
    reduced = true                         # optional: holds on the reduced run too (see [reduced])

    [reduced]                              # the spec's sweep.samples (or replicates) of the reduced run
    samples = 64

`stated` is a number as written ("1,001", "7.5e5", "3.9 %", "< 0", "<= 1", "87-95 %"): a "%" scales
the measured value by 100, the digits give the rounding (the measured value must round to the stated
one: within half a unit of its last digit, or `tolerance`; `scale = 100` reads a number written
without "%" as percentage points), a leading <, <=, >, >= makes it a bound, and a range "a-b"
compares the smallest and the largest of a grouped value (by = ...), or of the two expressions of a
list, with a and b. Every claim's stated text (or its quote) must occur in README.md (or the file
`readme` names), so a number edited in one place and not the other is caught.

The expression language is parsed by `ast` and walked over a whitelist (nothing is eval'd): column
names, numbers, strings, true/false, pi, inf; + - * / ** and unary minus; == != < <= > >= (chained),
`in [..]`; and, or, not, or & | ~ (element-wise); row functions abs, sqrt, log, log10, exp,
round(x, n), isnan, isfinite, paired(x, cond) (x at the robot of the same draw and start in the arm where cond
holds: the arms are paired; paired(x, cond, on=[a, b]) pairs the rows equal in columns a and b
instead); and aggregations mean, median, sum, count, min, max, quantile(x, q),
nunique, all, any, each taking `where = cond` (a subset) and `by = expr` or `by = [expr, ..]` (one
value per group, which min, max, mean, median, count, all, any reduce in turn).
"""

from __future__ import annotations

import ast
import math
import re
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import pandas as pd

from .errors import InvalidInputError

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

CLAIMS_FILE = "claims.toml"
PAIR_KEYS = {"robots": ("sample", "replicate"), "teams": ("sample", "replicate")}  # arms share these


class Groups:
    """One value per group (an aggregation with `by =`): a pandas Series indexed by the group."""

    def __init__(self, series: pd.Series):
        self.series = series


_ARITH = {
    ast.Add: lambda a, b: a + b, ast.Sub: lambda a, b: a - b, ast.Mult: lambda a, b: a * b,
    ast.Div: lambda a, b: a / b, ast.Pow: lambda a, b: a**b,
}  # fmt: skip
_COMPARE = {
    ast.Eq: lambda a, b: a == b, ast.NotEq: lambda a, b: a != b, ast.Lt: lambda a, b: a < b,
    ast.LtE: lambda a, b: a <= b, ast.Gt: lambda a, b: a > b, ast.GtE: lambda a, b: a >= b,
}  # fmt: skip
_CONSTANTS = {"pi": math.pi, "inf": math.inf, "true": True, "false": False}
_ROW = {
    "abs": np.abs, "sqrt": np.sqrt, "log": np.log, "log10": np.log10, "exp": np.exp,
    "isnan": pd.isna, "isfinite": lambda x: np.isfinite(np.asarray(x, dtype=float)),
}  # fmt: skip
_AGGREGATIONS = ("mean", "median", "sum", "count", "min", "max", "quantile", "nunique", "all", "any")


def _reduce(how: str, values: pd.Series, q: float | None = None) -> float:
    if how == "count":  # robots where a condition holds, or non-missing values
        return float(values.astype(bool).sum()) if values.dtype == bool else float(values.notna().sum())
    if how in ("all", "any"):
        return float(getattr(values.astype(bool), how)())
    if how == "quantile":
        return float(values.astype(float).quantile(q))
    if values.dtype == bool:
        values = values.astype(float)
    return float(getattr(values, how)())


class Evaluator:
    """Evaluates one parsed expression over a frame (robots, teams or switches)."""

    def __init__(self, frame: pd.DataFrame, table: str = "robots"):
        self.frame = frame
        self.table = table

    def __call__(self, text: str):
        try:
            tree = ast.parse(text.strip(), mode="eval")
        except SyntaxError as exc:
            raise InvalidInputError(f"{text!r}: not an expression ({exc.msg})") from None
        try:
            return self.eval(tree.body, text)
        except InvalidInputError:
            raise
        except (TypeError, ValueError, KeyError, ZeroDivisionError) as exc:
            # e.g. `a == 'x' & b`, which binds as a == ('x' & b): & | bind tighter than ==
            first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            raise InvalidInputError(
                f"{text!r}: cannot evaluate ({first}); parenthesize comparisons joined by & or |"
            ) from None

    def eval(self, node, text: str):
        if isinstance(node, ast.Constant) and isinstance(node.value, (int, float, str, bool)):
            return node.value
        if isinstance(node, ast.Name):
            if node.id in self.frame.columns:
                return self.frame[node.id]
            if node.id in _CONSTANTS:
                return _CONSTANTS[node.id]
            raise InvalidInputError(f"{text!r}: {node.id!r} is not a column of the {self.table} table")
        if isinstance(node, (ast.List, ast.Tuple)):
            return [self.eval(e, text) for e in node.elts]
        if isinstance(node, ast.BinOp) and type(node.op) in _ARITH:
            return _combine(_ARITH[type(node.op)], self.eval(node.left, text), self.eval(node.right, text))
        if isinstance(node, ast.BinOp) and isinstance(node.op, (ast.BitAnd, ast.BitOr)):
            op = (lambda a, b: a & b) if isinstance(node.op, ast.BitAnd) else (lambda a, b: a | b)
            return _combine(op, self.eval(node.left, text), self.eval(node.right, text))
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd, ast.Not, ast.Invert)):
            value = self.eval(node.operand, text)
            if isinstance(node.op, (ast.Not, ast.Invert)):
                return _combine(lambda a, _: ~a if isinstance(a, pd.Series) else not a, value, None)
            return _combine(lambda a, _: -a if isinstance(node.op, ast.USub) else a, value, None)
        if isinstance(node, ast.BoolOp):
            values = [self.eval(v, text) for v in node.values]
            out = values[0]
            for v in values[1:]:
                out = _combine((lambda a, b: a & b) if isinstance(node.op, ast.And) else (lambda a, b: a | b),
                               out, v)  # fmt: skip
            return out
        if isinstance(node, ast.Compare):
            return self._compare(node, text)
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name):
            return self._call(node, text)
        raise InvalidInputError(
            f"{text!r}: {ast.unparse(node)!r} is not allowed; claims take columns, numbers, strings,"
            " arithmetic, comparisons, and/or/not and the functions of docs/claims.md"
        )

    def _compare(self, node: ast.Compare, text: str):
        left = self.eval(node.left, text)
        out = None
        for op, right_node in zip(node.ops, node.comparators, strict=True):
            right = self.eval(right_node, text)
            if isinstance(op, (ast.In, ast.NotIn)):
                if not isinstance(left, pd.Series) or not isinstance(right, list):
                    raise InvalidInputError(f"{text!r}: `in` takes a column on the left and a [list]")
                value = left.isin(right)
                value = ~value if isinstance(op, ast.NotIn) else value
            elif type(op) in _COMPARE:
                value = _combine(_COMPARE[type(op)], left, right)
            else:
                raise InvalidInputError(f"{text!r}: the comparison {type(op).__name__} is not allowed")
            out = value if out is None else out & value
            left = right
        return out

    def _call(self, node: ast.Call, text: str):
        name = node.func.id
        keywords = {k.arg: k.value for k in node.keywords}
        if name in _ROW or name in ("round", "paired"):
            if set(keywords) - ({"on"} if name == "paired" else set()):
                raise InvalidInputError(
                    f"{text!r}: {name}() takes no keywords" + (" but on=" if name == "paired" else "")
                )
            args = [self.eval(a, text) for a in node.args]
            if name == "round":
                if len(args) != 2 or not isinstance(args[1], int):
                    raise InvalidInputError(f"{text!r}: round(x, digits) takes a value and an integer")
                return _combine(lambda a, _: np.round(a, args[1]), args[0], None)
            if name == "paired":
                if len(args) != 2:
                    raise InvalidInputError(f"{text!r}: paired(x, cond) takes a value and a condition")
                on = None
                if "on" in keywords:
                    node_on = keywords["on"]
                    elts = node_on.elts if isinstance(node_on, (ast.List, ast.Tuple)) else [node_on]
                    if not all(isinstance(e, ast.Name) and e.id in self.frame.columns for e in elts):
                        raise InvalidInputError(f"{text!r}: paired(on=...) takes column names")
                    on = tuple(e.id for e in elts)
                return self._paired(*args, text=text, on=on)
            if len(args) != 1:
                raise InvalidInputError(f"{text!r}: {name}() takes one argument")
            return _combine(lambda a, _: _ROW[name](a), args[0], None)
        if name not in _AGGREGATIONS:
            raise InvalidInputError(f"{text!r}: {name}() is not a function of claims")
        unknown = set(keywords) - {"where", "by"}
        if unknown:
            raise InvalidInputError(f"{text!r}: {name}() takes where= and by=, not {sorted(unknown)[0]}=")
        want = 2 if name == "quantile" else 1
        if len(node.args) != want:
            raise InvalidInputError(f"{text!r}: {name}() takes {want} positional argument(s)")
        value = self.eval(node.args[0], text)
        q = self.eval(node.args[1], text) if name == "quantile" else None
        if isinstance(value, Groups):  # reduce the per-group values
            if keywords:
                raise InvalidInputError(f"{text!r}: {name}() of grouped values takes no where= or by=")
            return _reduce(name, value.series, q)
        series = self._rows(value, text)
        if "where" in keywords:
            mask = self._rows(self.eval(keywords["where"], text), text)
            if mask.dtype != bool:
                raise InvalidInputError(f"{text!r}: where= must be a condition (true or false per row)")
            series = series[mask]
        if "by" in keywords:
            by = self.eval(keywords["by"], text)
            keys = [self._rows(k, text).loc[series.index] for k in (by if isinstance(by, list) else [by])]
            return Groups(series.groupby(keys).agg(lambda s: _reduce(name, s, q)))
        return _reduce(name, series, q)

    def _rows(self, value, text: str) -> pd.Series:
        if isinstance(value, pd.Series):
            return value
        if isinstance(value, Groups):
            raise InvalidInputError(f"{text!r}: a grouped value cannot be used per row")
        return pd.Series(value, index=self.frame.index)

    def _paired(self, value, cond, *, text: str, on: tuple[str, ...] | None = None) -> pd.Series:
        keys = list(on) if on else [k for k in PAIR_KEYS.get(self.table, ()) if k in self.frame.columns]
        if not keys:
            raise InvalidInputError(f"{text!r}: paired() needs the {self.table} table's pairing columns")
        value, cond = self._rows(value, text), self._rows(cond, text)
        other = self.frame.loc[cond.astype(bool), keys].assign(_v=value[cond.astype(bool)])
        if other.duplicated(keys).any():
            raise InvalidInputError(f"{text!r}: paired(): the condition selects more than one row per pair")
        merged = self.frame[keys].merge(other, on=keys, how="left")
        return pd.Series(merged["_v"].to_numpy(), index=self.frame.index)


def _combine(op, a, b):
    """`op` over plain values, per-row Series, or per-group values (aligned by group)."""
    if isinstance(a, Groups) or isinstance(b, Groups):
        sa = a.series if isinstance(a, Groups) else a
        sb = b.series if isinstance(b, Groups) else b
        return Groups(op(sa, sb))
    return op(a, b)


# ---- stated values -------------------------------------------------------------------------------

_NUMBER = r"-?(?:\d{1,3}(?:,\d{3})+|\d+)?(?:\.\d+)?(?:e[+-]?\d+)?"
_STATED = re.compile(
    rf"^\s*(?P<op><=|>=|<|>)?\s*(?P<a>{_NUMBER})(?:\s*(?:-|to)\s*(?P<b>{_NUMBER}))?\s*(?P<pct>%)?\s*$"
)


@dataclass(frozen=True)
class Stated:
    """A number as the README writes it: a bound or a value (or a range), and its rounding."""

    text: str
    op: str  # "=", "<", "<=", ">", ">=", "range"
    low: float
    high: float
    half_unit: float  # the rounding: measured must lie within this of the stated value
    scale: float  # 100 for a percentage


def _half_unit(number: str) -> float:
    exponent = number.lower().partition("e")[2]
    return 0.5 * 10.0 ** (-_decimals(number)) * 10.0 ** (int(exponent) if exponent else 0)


def parse_stated(text: str, tolerance: float | None = None) -> Stated:
    match = _STATED.match(str(text))
    if not match or not any(c.isdigit() for c in match["a"]):
        raise InvalidInputError(
            f"stated = {text!r}: expected a number as written,"
            " e.g. '3.9 %', '1,001', '7.5e5', '<= 1', '87-95 %'"
        )
    a = match["a"].replace(",", "")
    b = match["b"].replace(",", "") if match["b"] else None
    if b is not None and match["op"]:
        raise InvalidInputError(f"stated = {text!r}: a range takes no <, <=, > or >=")
    half = tolerance if tolerance is not None else max(_half_unit(a), _half_unit(b) if b else 0.0)
    op = "range" if b is not None else (match["op"] or "=")
    return Stated(str(text), op, float(a), float(b if b else a), half, 100.0 if match["pct"] else 1.0)


def _agrees(stated: Stated, low: float, high: float) -> bool:
    lo, hi = low * stated.scale, high * stated.scale
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return False
    eps = 1e-9 * max(1.0, abs(stated.low), abs(stated.high))
    if stated.op == "=":
        return abs(lo - stated.low) <= stated.half_unit + eps
    if stated.op == "range":
        return (
            abs(lo - stated.low) <= stated.half_unit + eps and abs(hi - stated.high) <= stated.half_unit + eps
        )
    return {"<": lo < stated.low, "<=": lo <= stated.low + eps, ">": lo > stated.low,
            ">=": lo >= stated.low - eps}[stated.op]  # fmt: skip


# ---- claims files --------------------------------------------------------------------------------


@dataclass(frozen=True)
class Claim:
    name: str
    expr: tuple[str, ...]  # one expression, or two (the ends of a range)
    stated: Stated
    table: str = "robots"
    quote: str | None = None
    reduced: bool = False


@dataclass(frozen=True)
class Outcome:
    claim: Claim
    measured: str
    ok: bool
    in_readme: bool


@dataclass(frozen=True)
class ClaimsFile:
    claims: list[Claim]
    reduced: dict  # sweep keys (samples, replicates) of the reduced run that tests check
    readme: str = "README.md"  # where the stated numbers are written, relative to the study folder


_CLAIM_KEYS = ("name", "expr", "stated", "table", "quote", "reduced", "tolerance", "scale")


def parse_claims(text: str, where: str = CLAIMS_FILE) -> ClaimsFile:
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InvalidInputError(f"{where}: not valid TOML ({exc})") from None
    unknown = set(data) - {"claim", "reduced", "readme"}
    if unknown:
        raise InvalidInputError(
            f"{where}: unknown table {sorted(unknown)[0]!r}; it takes [[claim]] and [reduced]"
        )
    claims, names = [], set()
    for i, entry in enumerate(data.get("claim", [])):
        label = f"{where}: claim[{i}]"
        bad = set(entry) - set(_CLAIM_KEYS)
        if bad:
            raise InvalidInputError(
                f"{label}: unknown key {sorted(bad)[0]!r}; a claim takes {', '.join(_CLAIM_KEYS)}"
            )
        for key in ("name", "expr", "stated"):
            if key not in entry:
                raise InvalidInputError(f"{label}: missing {key}")
        name = str(entry["name"])
        if name in names:
            raise InvalidInputError(f"{label}: name {name!r} is used twice")
        names.add(name)
        expr = entry["expr"]
        expr = (expr,) if isinstance(expr, str) else tuple(expr)
        if not expr or len(expr) > 2 or not all(isinstance(e, str) for e in expr):
            raise InvalidInputError(f"{label} ({name}): expr must be an expression or a list of two")
        try:
            stated = parse_stated(entry["stated"], entry.get("tolerance"))
        except InvalidInputError as exc:
            raise InvalidInputError(f"{label} ({name}): {exc}") from None
        if "scale" in entry:  # e.g. 100 for percentage points written without "%"
            stated = replace(stated, scale=float(entry["scale"]))
        if len(expr) == 2 and stated.op != "range":
            raise InvalidInputError(f"{label} ({name}): two expressions need a range 'a-b' as stated")
        table = entry.get("table", "robots")
        if table not in ("robots", "teams", "switches"):
            raise InvalidInputError(
                f"{label} ({name}): table = {table!r}: expected robots, teams or switches"
            )
        claims.append(Claim(name, expr, stated, table, entry.get("quote"), bool(entry.get("reduced", False))))
    reduced = data.get("reduced", {})
    for key, value in reduced.items():
        if key not in ("samples", "replicates") or isinstance(value, bool) or not isinstance(value, int):
            raise InvalidInputError(
                f"{where}: reduced.{key} = {value!r}: [reduced] takes samples and replicates (integers)"
            )
    readme = data.get("readme", "README.md")
    if not isinstance(readme, str):
        raise InvalidInputError(f"{where}: readme = {readme!r}: expected a path relative to the study folder")
    return ClaimsFile(claims, dict(reduced), readme)


def read_claims(study: str | Path) -> ClaimsFile:
    path = Path(study) / CLAIMS_FILE
    try:
        text = path.read_text()
    except OSError as exc:
        raise InvalidInputError(f"{path}: cannot read the claims ({exc.strerror})") from None
    return parse_claims(text, str(path))


def frames(data) -> dict[str, pd.DataFrame]:
    """The tables a claim may name: robots (or teams), and the switch log with its robot's columns."""
    if hasattr(data, "teams"):
        return {"teams": data.teams, "switches": data.switches}
    robots = data.robots
    extra = [c for c in robots.columns if c not in data.switches.columns]
    switches = data.switches.merge(robots[["robot", *extra]], on="robot", how="left")
    return {"robots": robots, "switches": switches}


def measure(claim: Claim, tables: dict[str, pd.DataFrame]) -> tuple[float, float]:
    """The measured value of a claim: (value, value), or the ends of a range."""
    table = claim.table
    if table == "robots" and "teams" in tables:  # the default names a team sweep's main table too
        table = "teams"
    if table not in tables:
        raise InvalidInputError(f"claim {claim.name!r}: this dataset has no {table} table")
    evaluator = Evaluator(tables[table], table)
    values = []
    for expr in claim.expr:
        try:
            values.append(evaluator(expr))
        except InvalidInputError as exc:
            raise InvalidInputError(f"claim {claim.name!r}: {exc}") from None
    if len(values) == 2:
        return _scalar(claim, values[0]), _scalar(claim, values[1])
    (value,) = values
    if isinstance(value, Groups):
        if claim.stated.op != "range":
            # a bound holds for every group: compare its extreme
            s = value.series.astype(float)
            extreme = s.max() if claim.stated.op in ("<", "<=") else s.min()
            if claim.stated.op == "=":
                raise InvalidInputError(f"claim {claim.name!r}: a grouped value needs a range or a bound")
            return float(extreme), float(extreme)
        s = value.series.astype(float)
        return float(s.min()), float(s.max())
    v = _scalar(claim, value)
    return v, v


def _scalar(claim: Claim, value) -> float:
    if isinstance(value, (pd.Series, Groups, list)):
        raise InvalidInputError(f"claim {claim.name!r}: the expression gives one value per row; aggregate it")
    return float(value)


def _normalize(text: str) -> str:
    return " ".join(text.split())


def check(study: str | Path, data, *, reduced: bool = False) -> list[Outcome]:
    """Every claim of `study` (or, with reduced, those marked reduced) measured on `data`."""
    study = Path(study)
    parsed = read_claims(study)
    claims = [c for c in parsed.claims if c.reduced] if reduced else parsed.claims
    readme_path = study / parsed.readme
    readme = _normalize(readme_path.read_text()) if readme_path.exists() else ""
    tables = frames(data)
    out = []
    for claim in claims:
        low, high = measure(claim, tables)
        ok = _agrees(claim.stated, low, high)
        quoted = _normalize(claim.quote) if claim.quote else _normalize(claim.stated.text)
        in_readme = quoted in readme
        out.append(Outcome(claim, _show(claim.stated, low, high), ok, in_readme))
    return out


def _show(stated: Stated, low: float, high: float) -> str:
    decimals = max(_decimals(n) for n in re.findall(r"\d[\d,.]*(?:e[+-]?\d+)?", stated.text) or ["0"])

    def one(v: float) -> str:
        x = v * stated.scale
        if not math.isfinite(x):
            return str(x)
        if x != 0 and (abs(x) >= 1e6 or abs(x) < 1e-3):
            return f"{x:.3g}"
        if float(x).is_integer():
            return f"{x:,.0f}"
        return f"{x:.{decimals + 2}f}"

    pct = " %" if "%" in stated.text else ""
    return f"{one(low)}-{one(high)}{pct}" if stated.op == "range" else f"{one(low)}{pct}"


def _decimals(number: str) -> int:
    mantissa = number.lower().partition("e")[0]
    return len(mantissa.split(".")[1]) if "." in mantissa else 0


def table(outcomes: list[Outcome]) -> str:
    """The outcomes as a plain-text table: name, stated, measured, verdict."""
    rows = [("claim", "stated", "measured", "")]
    for o in outcomes:
        verdict = "ok" if o.ok and o.in_readme else ("MISMATCH" if not o.ok else "NOT IN README")
        rows.append((o.claim.name, o.claim.stated.text, o.measured, verdict))
    widths = [max(len(r[i]) for r in rows) for i in range(3)]
    return "\n".join(
        f"{r[0]:<{widths[0]}}  {r[1]:>{widths[1]}}  {r[2]:>{widths[2]}}  {r[3]}".rstrip() for r in rows
    )
