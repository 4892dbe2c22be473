"""The one read-only-array helper: stages exchange frozen dataclasses whose arrays cannot be written."""

from __future__ import annotations

import numpy as np


def readonly(a, dtype=None) -> np.ndarray:
    """A C-contiguous array with the values of ``a`` (copied only when needed) that cannot be written.

    Args:
        a: array-like.
        dtype: optional dtype to convert to.
    """
    out = np.ascontiguousarray(a, dtype=dtype)
    out.setflags(write=False)
    return out


__all__ = ["readonly"]
