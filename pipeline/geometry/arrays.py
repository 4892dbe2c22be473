"""The one home of read-only arrays: stages exchange frozen dataclasses whose arrays cannot be written.

:func:`readonly` copies what the caller may still write; :func:`freeze` flags arrays a stage owns.
"""

from __future__ import annotations

import numpy as np


def readonly(a, dtype=None) -> np.ndarray:
    """A C-contiguous array with the values of ``a`` that cannot be written.

    A writable input is copied (the caller keeps its own array writable); an input that is already a
    read-only C-contiguous array of the requested dtype is returned as is.

    Args:
        a: array-like.
        dtype: optional dtype to convert to.
    """
    if (
        isinstance(a, np.ndarray)
        and not a.flags.writeable
        and a.flags.c_contiguous
        and (dtype is None or a.dtype == np.dtype(dtype))
    ):
        return a
    out = np.array(a, dtype=dtype, order="C")
    out.setflags(write=False)
    return out


def freeze(*arrays: np.ndarray) -> None:
    """Make arrays read-only in place (no copy): for arrays a stage created itself and hands over."""
    for arr in arrays:
        arr.setflags(write=False)


def inner_hits(s: np.ndarray, values, tol: float = 1e-12) -> list[int]:
    """Indices k of the inner samples of ``s`` (N,) (0 < k < N - 1) lying within ``tol`` of a value.

    E.g. the waypoints (arc lengths ``s`` [m]) that sit on a seam's pivot ends (``values`` [m]).
    """
    s, v = np.asarray(s, dtype=float), np.asarray(values, dtype=float).reshape(-1)
    if len(s) < 3 or not len(v):
        return []
    hit = np.any(np.abs(s[1:-1, None] - v[None]) <= tol, axis=1)
    return (np.flatnonzero(hit) + 1).tolist()


def merge_intervals(spans) -> list[list[float]]:
    """The union of intervals ``spans`` ((a, b) pairs): sorted disjoint [a, b] lists, empty ones dropped."""
    out: list[list[float]] = []
    for a, b in sorted((float(a), float(b)) for a, b in spans):
        if b <= a:
            continue
        if out and a <= out[-1][1]:
            out[-1][1] = max(out[-1][1], b)
        else:
            out.append([a, b])
    return out


__all__ = ["freeze", "inner_hits", "merge_intervals", "readonly"]
