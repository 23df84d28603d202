"""Read-only array copies for the frozen values of every stage."""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt


def readonly(array: npt.ArrayLike, dtype: Any) -> np.ndarray:
    """Return a read-only copy of ``array`` as ``dtype``.

    Examples
    --------
    >>> a = readonly([1, 2], np.int64)
    >>> a.flags.writeable
    False
    """
    out = np.array(array, dtype=dtype, copy=True)
    out.flags.writeable = False
    return out
