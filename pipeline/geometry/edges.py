"""Edges of a closed triangle mesh, each with its two triangles (vectorised); segments chained into paths."""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Collection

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


def chain_segments(seg: np.ndarray, stops: Collection[int] = ()) -> list[tuple[list[int], list[int], bool]]:
    """Order segments (M, 2) of node ids into paths: ``(nodes, segment indices, closed)``.

    A path runs through nodes of degree 2 and stops at nodes of any other degree and at ``stops``;
    open paths start at those nodes (in node-id order), loops at their lowest unused segment (a loop's
    nodes do not repeat its first node). Deterministic.
    """
    adj: dict[int, list[int]] = defaultdict(list)
    for i, (a, b) in enumerate(seg.tolist()):
        adj[a].append(i)
        adj[b].append(i)
    used = np.zeros(len(seg), dtype=bool)
    is_stop = {n for n, e in adj.items() if len(e) != 2 or n in stops}
    out: list[tuple[list[int], list[int], bool]] = []

    def walk(n0: int, i0: int) -> tuple[list[int], list[int]]:
        nodes, segs, n, i = [n0], [], n0, i0
        while True:
            used[i] = True
            segs.append(i)
            a, b = int(seg[i, 0]), int(seg[i, 1])
            n = b if a == n else a
            nodes.append(n)
            if n in is_stop:
                break
            nxt = [j for j in adj[n] if not used[j]]
            if not nxt:
                break
            i = nxt[0]
        return nodes, segs

    for n in sorted(is_stop):
        for i in adj[n]:
            if not used[i]:
                nodes, segs = walk(n, i)
                out.append((nodes, segs, False))
    for i in range(len(seg)):
        if not used[i]:
            nodes, segs = walk(int(seg[i, 0]), i)
            closed = nodes[0] == nodes[-1]
            out.append((nodes[:-1] if closed else nodes, segs, closed))
    return out


__all__ = ["chain_segments", "paired_edges"]
