"""Types of the public API's arguments, for annotations (checked by mypy: tests/test_typing.py)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Union

import numpy as np
import numpy.typing as npt

if TYPE_CHECKING:
    import pandas as pd

# A column: a scalar (broadcast) or a 1-D array of one value per robot.
Column = Union[float, int, bool, str, npt.ArrayLike]
# The robots of a run: a DataFrame, or a mapping of column name to a scalar or a 1-D array.
Robots = Union["pd.DataFrame", Mapping[str, Column]]
# cm_bound's result: a float for scalar input, else an array of the broadcast shape.
Bound = Union[float, npt.NDArray[np.float64]]
