"""Types of the public API's arguments, for annotations (checked by mypy: tests/test_typing.py)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, TypeAlias

import numpy as np
import numpy.typing as npt
import pandas as pd

# A column: a scalar (broadcast) or a 1-D array of one value per robot.
Column: TypeAlias = float | int | bool | str | npt.ArrayLike
# The robots of a run: a DataFrame, or a mapping of column name to a scalar or a 1-D array.
Robots: TypeAlias = pd.DataFrame | Mapping[str, Column]
# cm_bound's result: a float for scalar input, else an array of the broadcast shape.
Bound: TypeAlias = float | npt.NDArray[np.float64]

if TYPE_CHECKING:  # the results import this module's neighbours: named for the checker only
    from ._result import Result
    from .team._result import TeamResult

    # What the plots draw: any result with a trajectory.
    AnyResult: TypeAlias = Result | TeamResult
