"""Edges of a closed triangle mesh, each with its two triangles (vectorised)."""

from __future__ import annotations

import numpy as np

from pipeline.errors import SpecError


def paired_edges(faces: np.ndarray, n_vertices: int, where: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Undirected edges of a closed 2-manifold: the half-edge u -> v of its first triangle and both triangles.

    Args:
        faces: triangles (F, 3), vertex indices.
        n_vertices: number of vertices (for the edge keys).
        where: what the mesh is, for the error message.

    Returns:
        ``he`` (E, 2) the edge as it runs in triangle ``t_a``, ``t_a`` (E,) and ``t_b`` (E,) the other
        triangle; edges in order of their (min, max) vertex key.

    Raises:
        SpecError: an edge is not shared by exactly two triangles (not a closed 2-manifold).
    """
    F = np.asarray(faces)
    he = np.stack([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]], 1).reshape(-1, 2)
    tri = np.repeat(np.arange(len(F)), 3)
    key = he.min(1) * (n_vertices + 1) + he.max(1)
    order = np.argsort(key, kind="stable")
    ks = key[order]
    if len(ks) % 2 or np.any(ks[0::2] != ks[1::2]):
        raise SpecError(f"{where} is not a closed 2-manifold (edges not paired)")
    first, second = order[0::2], order[1::2]
    return he[first], tri[first], tri[second]


__all__ = ["paired_edges"]
