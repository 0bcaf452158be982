"""Values as JSON holds them: the one conversion every results file and ``--json`` uses.

JSON has no NaN or infinity (``json.dumps(..., allow_nan=False)`` refuses them), so a
number that is not finite (a run that diverged, a ratio with nothing to compare) is
written as null; numpy scalars and arrays become Python numbers and lists.

>>> import numpy as np
>>> jsonable({"a": np.float64(1.5), "b": (1, float("nan")), "c": np.array([2, 3])})
{'a': 1.5, 'b': [1, None], 'c': [2, 3]}
>>> finite_or_none(float("inf")) is None, finite_or_none(2)
(True, 2.0)
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["jsonable", "finite_or_none"]


def finite_or_none(x) -> float | None:
    """x as a float, or None when it is None, NaN or infinite."""
    return None if x is None or not math.isfinite(x) else float(x)


def jsonable(obj):
    """obj with tuples as lists, numpy scalars as Python numbers and NaN/inf as None."""
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        return finite_or_none(float(obj))
    return obj
