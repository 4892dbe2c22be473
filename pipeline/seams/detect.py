"""Automatic weld-joint detection on CAD bodies: the inside corners where a weld goes.

Pipeline (:func:`detect_joints`):

1. **Union with provenance.** Every body becomes a manifold3d ``Manifold`` built from its mesh with
   one run whose original ID is reserved for it (``Manifold.reserve_ids``, ``run_original_id``) and
   ``face_id`` = its triangle index, so the boolean keeps, per output triangle, the original body
   (``run_original_id`` over ``run_index``) and the original triangle (``face_id``). The bodies are
   united with ``batch_boolean(Add)``. Face normals are taken from the ORIGINAL triangles, so
   slivers created by the boolean along the seams do not disturb them.
2. **Edges.** For every edge of the union with triangles t_A (whose half-edge runs u -> v) and t_B:
   theta = angle between the two face normals (0 = coplanar, pi/2 = a square corner), the edge is
   concave (an inside corner) when ``(n_A x n_B) . (v - u) < 0``. The opening angle (air wedge) of a
   concave edge is ``pi - theta``.

   * two different bodies, concave, theta >= ``flush_angle``: a **corner** edge (fillet, groove, saddle);
   * two different bodies, theta < ``flush_angle``: a **flush** edge (butt);
   * one body, concave, theta in ``crease_range``: a **crease** edge (fused single-body meshes).

3. **Chain** the edges of each group (body pair and edge class) into polylines. A polyline stops at
   nodes of degree != 2, at nodes shared with another group, and at junctions of >= 3 bodies; closed
   loops stay closed. It is split where it turns sharply (interior angle < ``corner_angle``; pi is
   straight, a square corner is pi/2 and is kept) or where the nominal torch axis (the bisector of the
   two face normals) turns by more than ``flip_angle`` (the torch would have to jump to the other side,
   e.g. from the top fillet of a lap to the one underneath).
4. **Drop** flush pieces that run between two corner pieces of the same pair (the flush ends of a T,
   corner or lap joint: nothing to weld) and pieces shorter than ``min_length``.
5. **Classify**: ``butt`` (flush faces), ``groove`` (concave, opening < ``groove_angle``: a V/bevel
   preparation), ``saddle`` (both bodies' normals turn by more than 10 deg along a smooth seam: pipe on
   pipe), else ``fillet`` (T, corner, lap, plate on plate). Source: ``intersection`` when the two
   bodies overlap (manifold3d intersection volume > 1e-6 of the smaller body), ``contact`` when they
   only touch, ``crease`` for single-body creases.
6. **Orient and order** (deterministic, independent of mesh numbering): an open seam starts at its end
   with the larger (x, y, z) (rounded to 0.1 um); a loop starts at its point of largest (x, y, z) and
   runs counter-clockwise about the first world axis among +z, +x, +y on which its area vector has at
   least 10 % of its length. Seams are ordered by body pair (body order), source, then start point
   (descending x, y, z) and named ``<a>_<b>_<k>`` (``<a>_crease_<k>`` for creases), k from 1 per pair.

Points are vertices of the union (exactly on both bodies' tessellated surfaces; sharp corners stay
polyline corners). Per point the two face normals n_a (body a) and n_b (body b) are the mean of the
adjacent segments' face normals; the nominal torch axis is -(n_a + n_b)/|n_a + n_b| (45 deg work angle
in a 90 deg corner). For creases n_a is the face on the left of the travel direction (seen from outside).
"""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Literal

import manifold3d as m3d
import numpy as np

from pipeline.cell.model import Solid
from pipeline.cell.workpiece import solid_manifold
from pipeline.errors import SpecError
from pipeline.geometry.arrays import readonly
from pipeline.geometry.edges import chain_segments, paired_edges

SeamKind = Literal["fillet", "saddle", "butt", "groove"]
SeamSource = Literal["contact", "intersection", "crease"]
KINDS: tuple[str, ...] = ("fillet", "saddle", "butt", "groove")
SOURCES: tuple[str, ...] = ("contact", "intersection", "crease")

_CLASSES = ("", "corner", "flush", "crease")  # edge classes (index 0: not a joint edge)
_CORNER_REPORT = math.radians(20.0)  # a kept polyline turn larger than this is listed in corner_angles
_SADDLE_SPREAD = math.radians(10.0)


@dataclass(frozen=True)
class DetectedSeam:
    """One detected weld joint, a polyline on the edges of the bodies' union.

    Attributes:
        name: ``<a>_<b>_<k>`` (``<a>_crease_<k>``), unique within one detection.
        kind: ``fillet``, ``saddle``, ``butt`` or ``groove``.
        bodies: the two body names (a, b), in body order (a crease: (a, a)).
        source: ``contact``, ``intersection`` or ``crease``.
        points: polyline points (P, 3) [m], vertices of the union; a loop does not repeat its first point.
        normals_a: outward unit normal (P, 3) of body a's faces at each point.
        normals_b: outward unit normal (P, 3) of body b's faces at each point.
        closed: True for a closed loop.
        length: polyline length [m] (a loop includes its closing segment).
        corner_angles: interior angles [rad] (pi = straight) of the sharp corners kept inside the seam
            (turn > 20 deg), in travel order.
        end_angles: for an open seam the interior angle [rad] at the start and end where it was split
            from a neighbour (sharp corner or torch flip), None for a free end or a junction.
        segment_normals_a: body a's face normal per polyline segment (S, 3), S = P for a loop (segment k
            joins points k and k + 1 mod P), else P - 1; at a sharp corner the point normals average
            two faces, the segment normals keep each face (what the planner's corner pivots need).
            Empty (0, 3) when not given.
        segment_normals_b: the same for body b.
    """

    name: str
    kind: SeamKind
    bodies: tuple[str, str]
    source: SeamSource
    points: np.ndarray
    normals_a: np.ndarray
    normals_b: np.ndarray
    closed: bool
    length: float
    corner_angles: tuple[float, ...] = ()
    end_angles: tuple[float | None, float | None] = (None, None)
    segment_normals_a: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    segment_normals_b: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))

    def __post_init__(self) -> None:
        n = len(self.points)
        for k in ("points", "normals_a", "normals_b"):
            a = readonly(np.reshape(getattr(self, k), (-1, 3)), float)
            if a.shape != (n, 3):
                raise ValueError(f"pipeline.seams.detect.DetectedSeam {self.name}: {k} must be ({n}, 3)")
            object.__setattr__(self, k, a)
        nseg = n if self.closed else max(n - 1, 0)
        for k in ("segment_normals_a", "segment_normals_b"):
            a = readonly(np.reshape(getattr(self, k), (-1, 3)), float)
            if a.shape not in ((0, 3), (nseg, 3)):
                raise ValueError(
                    f"pipeline.seams.detect.DetectedSeam {self.name}: {k} must be ({nseg}, 3) or empty"
                )
            object.__setattr__(self, k, a)

    @property
    def torch_axes(self) -> np.ndarray:
        """Nominal torch axes (P, 3): -(n_a + n_b)/|n_a + n_b| (pointing into the joint)."""
        s = self.normals_a + self.normals_b
        return -s / np.maximum(np.linalg.norm(s, axis=1, keepdims=True), 1e-300)

    @property
    def opening_angles(self) -> np.ndarray:
        """Opening (air wedge) angle (P,) [rad] between the two faces: pi/2 in a square inside corner."""
        c = np.clip(np.einsum("ij,ij->i", self.normals_a, self.normals_b), -1.0, 1.0)
        return np.pi - np.arccos(c)


@dataclass(frozen=True)
class UnionMesh:
    """The union of bodies with per-triangle provenance.

    Attributes:
        vertices: (V, 3) [m]; faces: (F, 3) int64, outward orientation.
        tri_body: (F,) index of the body each triangle comes from.
        tri_normal: (F, 3) unit normal of the ORIGINAL body triangle each triangle comes from.
        names: body names, in body order.
        manifolds: the bodies as manifold3d ``Manifold`` (same order), for pairwise booleans.
    """

    vertices: np.ndarray
    faces: np.ndarray
    tri_body: np.ndarray
    tri_normal: np.ndarray
    names: tuple[str, ...]
    manifolds: tuple


def _unit_normals(V: np.ndarray, F: np.ndarray) -> np.ndarray:
    n = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    return n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-300)


def unite_bodies(bodies, snap: float | None = 1e-6) -> UnionMesh:
    """Unite bodies (objects with ``name``, ``vertices`` (V, 3) [m], ``faces`` (F, 3)) keeping provenance.

    ``snap`` [m]: vertex coordinates are rounded to this grid first (None: not), so faces that touch
    in the CAD but differ by float noise (float32 GLB from cascadio, placement transforms: ~1e-8 m)
    coincide exactly; manifold3d's booleans are exact, and a 1 nm gap would otherwise be no contact.

    Raises:
        SpecError: no bodies, a body manifold3d does not accept as a closed oriented 2-manifold, or a
            failed union.
    """
    bodies = list(bodies)
    if not bodies:
        raise SpecError("detect_joints: no bodies (valid: at least one closed body)")
    mans, normals = [], []
    base_id = int(m3d.Manifold.reserve_ids(len(bodies)))
    for k, b in enumerate(bodies):
        V = np.array(b.vertices, dtype=np.float64, order="C")
        if snap:
            V = np.ascontiguousarray(np.round(V / snap) * snap)
        F = np.array(b.faces, dtype=np.uint64, order="C")
        mesh = m3d.Mesh64(
            vert_properties=V,
            tri_verts=F,
            run_index=np.array([0, 3 * len(F)], dtype=np.uint64),
            run_original_id=np.array([base_id + k], dtype=np.uint32),
            face_id=np.arange(len(F), dtype=np.uint64),
        )
        man = m3d.Manifold(mesh)
        if man.status() != m3d.Error.NoError or man.is_empty():
            raise SpecError(
                f"detect_joints: body '{b.name}' is not a closed oriented 2-manifold "
                f"(manifold3d: {man.status().name}) (valid: watertight bodies)"
            )
        mans.append(man)
        normals.append(_unit_normals(V, F.astype(np.int64)))
    union = mans[0] if len(mans) == 1 else m3d.Manifold.batch_boolean(mans, m3d.OpType.Add)
    if union.status() != m3d.Error.NoError or union.is_empty():
        raise SpecError(f"detect_joints: the union of the bodies failed ({union.status().name})")
    mesh = union.to_mesh64()
    V = np.asarray(mesh.vert_properties, dtype=float)[:, :3]
    F = np.asarray(mesh.tri_verts, dtype=np.int64)
    mf, mt = np.asarray(mesh.merge_from_vert), np.asarray(mesh.merge_to_vert)
    if mf.size:
        remap = np.arange(len(V))
        remap[mf] = mt
        F = remap[F]
    run_index = np.asarray(mesh.run_index, dtype=np.int64) // 3
    run_orig = np.asarray(mesh.run_original_id, dtype=np.int64)
    id_to_body = {base_id + i: i for i in range(len(mans))}
    tri_body = np.full(len(F), -1, dtype=np.int64)
    for k, oid in enumerate(run_orig):
        tri_body[run_index[k] : run_index[k + 1]] = id_to_body.get(int(oid), -1)
    fid = np.asarray(mesh.face_id, dtype=np.int64)
    if np.any(tri_body < 0) or len(fid) != len(F):
        raise SpecError("detect_joints: the union lost the provenance of some triangles")
    tri_normal = np.empty((len(F), 3))
    for i, n in enumerate(normals):
        sel = tri_body == i
        tri_normal[sel] = n[fid[sel]]
    return UnionMesh(V, F, tri_body, tri_normal, tuple(b.name for b in bodies), tuple(mans))


def _edges(um: UnionMesh) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Undirected edges as half-edges u -> v of triangle tA (E, 2), tA (E,), and the other triangle (E,)."""
    return paired_edges(um.faces, len(um.vertices), "detect_joints: the union")


def _angle(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Angles (K,) [rad] between vector rows u, v (K, 3)."""
    c = np.einsum("ij,ij->i", u, v) / np.maximum(
        np.linalg.norm(u, axis=1) * np.linalg.norm(v, axis=1), 1e-300
    )
    return np.arccos(np.clip(c, -1.0, 1.0))


@dataclass
class _Run:
    nodes: list[int]
    segs: list[int]
    closed: bool
    group: tuple


def _chain(seg: np.ndarray, stops: set[int], group: tuple) -> list[_Run]:
    """Order segments (M, 2) of node ids into runs that stop at ``stops`` and at nodes of degree != 2."""
    return [_Run(nodes, segs, closed, group) for nodes, segs, closed in chain_segments(seg, stops)]


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-300)


def _split(P, NA, NB, closed, corner_angle, flip_angle):
    """Split one run at sharp corners / torch flips.

    Args:
        P: nodes (m, 3) [m].
        NA: per-segment normals of body a (m for a loop, else m - 1, 3).
        NB: per-segment normals of body b (same shape).
        closed: whether the run is a loop.
        corner_angle: split below this interior angle [rad].
        flip_angle: split above this turn of the torch axis [rad].

    Returns:
        list of (P, NA, NB, closed, end_angles, corner_angles), segment normals per piece.
    """
    m = len(P)
    nseg = m if closed else m - 1
    D = (np.roll(P, -1, axis=0) - P)[:nseg]
    Bs = _unit(NA + NB)
    if closed:
        prev, nxt, idx = np.roll(np.arange(nseg), 1), np.arange(nseg), np.arange(m)
    else:
        prev, nxt, idx = np.arange(nseg - 1), np.arange(1, nseg), np.arange(1, m - 1)
    turn = _angle(D[prev], D[nxt]) if len(idx) else np.zeros(0)
    flip = _angle(Bs[prev], Bs[nxt]) if len(idx) else np.zeros(0)
    interior = np.pi - turn
    cut = (interior < corner_angle) | (flip > flip_angle)
    node_interior = dict(zip(idx.tolist(), interior.tolist(), strict=True))
    cuts = idx[cut].tolist()
    pieces = []
    if not cuts:
        corners = tuple(a for i, a in zip(idx, interior, strict=True) if np.pi - a > _CORNER_REPORT)
        return [(P, NA, NB, closed, (None, None), corners)]
    if closed:
        r = cuts[0]
        order = np.r_[np.arange(r, m), np.arange(0, r + 1)]  # back to the first cut node
        segs = np.r_[np.arange(r, nseg), np.arange(0, r)]
        P, NA, NB = P[order], NA[segs], NB[segs]
        cuts = [(c - r) % m for c in cuts] + [m]
        node_interior = {(k - r) % m: a for k, a in node_interior.items()}
        node_interior[m] = node_interior[0]
        bounds = [0, *sorted(c for c in cuts if c > 0)]
    else:
        bounds = [0, *cuts, m - 1]
    for s, e in zip(bounds[:-1], bounds[1:], strict=True):
        if e <= s:
            continue
        ends = (
            node_interior.get(s) if (closed or s > 0) else None,
            node_interior.get(e) if e in cuts else None,
        )
        inner = [node_interior[k] for k in range(s + 1, e) if np.pi - node_interior[k] > _CORNER_REPORT]
        pieces.append((P[s : e + 1], NA[s:e], NB[s:e], False, ends, tuple(inner)))
    return pieces


def _corners(P: np.ndarray, closed: bool) -> tuple[float, ...]:
    """Interior angles [rad] at the vertices of a polyline (P, 3) turning by more than 20 deg, in order."""
    D = np.roll(P, -1, axis=0) - P
    if closed:
        prev, nxt = np.roll(D, 1, axis=0), D
    else:
        prev, nxt = D[:-2], D[1:-1]
    interior = np.pi - _angle(prev, nxt)
    return tuple(float(a) for a in interior if np.pi - a > _CORNER_REPORT)


def _node_normals(seg_n: np.ndarray, closed: bool) -> np.ndarray:
    if closed:
        n = seg_n + np.roll(seg_n, 1, axis=0)
    else:
        n = np.concatenate([seg_n[:1], seg_n[:-1] + seg_n[1:], seg_n[-1:]])
    return _unit(n)


def _key(p: np.ndarray) -> tuple:
    return tuple(np.round(p, 7).tolist())


def _orient(P, NA, NB, SA, SB, closed, ends, corners):
    """Apply the start/direction rules: the (possibly reversed / rotated) node and segment arrays.

    ``NA``/``NB`` are per node (m, 3), ``SA``/``SB`` per segment (m for a loop, else m - 1, 3).
    """
    if not closed:
        if _key(P[-1]) > _key(P[0]):
            rev = (P[::-1], NA[::-1], NB[::-1], SA[::-1], SB[::-1])
            return *rev, (ends[1], ends[0]), tuple(reversed(corners))
        return P, NA, NB, SA, SB, ends, corners
    area = 0.5 * np.cross(P, np.roll(P, -1, axis=0)).sum(0)
    sign = 1.0
    for ax in (2, 0, 1):
        if abs(area[ax]) >= 0.1 * np.linalg.norm(area):
            sign = float(np.sign(area[ax])) or 1.0
            break
    R = np.round(P, 7)
    start = int(np.lexsort((-R[:, 2], -R[:, 1], -R[:, 0]))[0])  # largest (x, y, z)
    order = np.r_[np.arange(start, len(P)), np.arange(0, start)]
    seg = order  # segment k joins order[k] -> order[k + 1]: segment order[k] going forward
    if sign < 0:
        order = np.r_[order[:1], order[1:][::-1]]
        seg = np.roll(order, -1)  # going backwards it is segment order[k + 1]
        corners = tuple(reversed(corners))
    return P[order], NA[order], NB[order], SA[seg], SB[seg], ends, corners


def _pair_source(ma, mb) -> str:
    """``intersection`` when two bodies overlap (volume > 1e-6 of the smaller one), else ``contact``."""
    (a0, a1), (b0, b1) = (np.reshape(m.bounding_box(), (2, 3)) for m in (ma, mb))
    if np.min(np.minimum(a1, b1) - np.maximum(a0, b0)) <= 1e-9:  # boxes only touch: cannot overlap
        return "contact"
    vmin = min(ma.volume(), mb.volume())
    return "intersection" if (ma ^ mb).volume() > 1e-6 * vmin else "contact"


def _pairs(names: tuple[str, ...], between) -> set[tuple[int, int]] | None:
    if between is None:
        return None
    seq = list(between)
    if len(seq) == 2 and all(isinstance(s, str) for s in seq):
        seq = [seq]
    out = set()
    for pair in seq:
        if len(pair) != 2:
            raise SpecError(f"detect_joints: between: {pair!r} is not a pair of body names")
        idx = []
        for n in pair:
            if n not in names:
                raise SpecError(f"detect_joints: between: no body '{n}' (valid: {', '.join(names)})")
            idx.append(names.index(n))
        out.add((min(idx), max(idx)))
    return out


def detect_joints(
    bodies,
    *,
    min_length: float = 0.010,
    corner_angle: float = math.radians(45.0),
    sources: Sequence[str] = SOURCES,
    between=None,
    crease_range: tuple[float, float] = (math.radians(30.0), math.radians(150.0)),
    kinds: Sequence[str] | None = None,
    flip_angle: float = math.radians(75.0),
    flush_angle: float = math.radians(20.0),
    groove_angle: float = math.radians(75.0),
    snap: float | None = 1e-6,
) -> tuple[DetectedSeam, ...]:
    """Detect the weld joints (inside corners) of a CAD part.

    Args:
        bodies: a :class:`~pipeline.cell.cad.CadPart` or a sequence of bodies (``name``, ``vertices``
            (V, 3) [m], ``faces`` (F, 3)), each a closed oriented 2-manifold.
        min_length: seams shorter than this [m] are dropped.
        corner_angle: split where the polyline's interior angle is below this [rad] (pi = straight;
            square corners, pi/2, are kept inside a seam).
        sources: which of ``contact``, ``intersection``, ``crease`` to report.
        between: None (all pairs), a pair of body names, or a sequence of pairs: only seams between them
            (creases: a pair (a, a)).
        crease_range: (lo, hi) [rad]: a single-body concave edge is a crease when the angle between
            its face normals is in [lo, hi] (pi/2 = square inside corner; tessellated concave curves have
            small angles, below lo).
        kinds: None (all) or a subset of ``fillet``, ``saddle``, ``butt``, ``groove``.
        flip_angle: split where the nominal torch axis turns by more than this [rad] at one vertex.
        flush_angle: faces of two bodies closer than this [rad] to coplanar form a flush (butt) edge.
        groove_angle: a concave joint with an opening below this [rad] is a ``groove``.
        snap: grid [m] the vertex coordinates are rounded to before the union (None: off), so
            faces touching within float noise count as contact (see :func:`unite_bodies`).

    Returns:
        The seams, in the deterministic order described in the module docstring.

    Raises:
        SpecError: unknown sources/kinds/body names, bodies that are not closed manifolds.
    """
    body_list = list(getattr(bodies, "bodies", bodies))
    for s in sources:
        if s not in SOURCES:
            raise SpecError(f"detect_joints: sources: unknown '{s}' (valid: {', '.join(SOURCES)})")
    for k in kinds or ():
        if k not in KINDS:
            raise SpecError(f"detect_joints: kinds: unknown '{k}' (valid: {', '.join(KINDS)})")
    um = unite_bodies(body_list, snap)
    names = um.names
    allowed = _pairs(names, between)
    V, tb, tn = um.vertices, um.tri_body, um.tri_normal
    he, tA, tB = _edges(um)
    nA, nB = tn[tA], tn[tB]
    e = V[he[:, 1]] - V[he[:, 0]]
    theta = _angle(nA, nB)
    concave = np.einsum("ij,ij->i", np.cross(nA, nB), e) < 0
    bA, bB = tb[tA], tb[tB]
    cls = np.zeros(len(he), dtype=np.int64)  # 0 none, else an index into _CLASSES
    diff = bA != bB
    cls[diff & (theta < flush_angle)] = _CLASSES.index("flush")
    cls[diff & (theta >= flush_angle) & concave] = _CLASSES.index("corner")
    if "crease" in sources:  # only on bodies that form no joint with another body (fused parts)
        lo, hi = crease_range
        joined = np.zeros(len(names), dtype=bool)
        joined[bA[cls > 0]] = True
        joined[bB[cls > 0]] = True
        cls[~diff & ~joined[bA] & concave & (theta >= lo) & (theta <= hi)] = _CLASSES.index("crease")
    # per edge: body a / b (a <= b) and which triangle is a's
    a_idx = np.minimum(bA, bB)
    b_idx = np.maximum(bA, bB)
    a_is_A = bA <= bB
    nb = len(names)
    gcode = (a_idx * nb + b_idx) * len(_CLASSES) + cls
    sel = np.flatnonzero(cls > 0)
    if allowed is not None:
        ok = np.isin(a_idx[sel] * nb + b_idx[sel], [a * nb + b for a, b in allowed])
        sel = sel[ok]
    sel = sel[np.argsort(gcode[sel], kind="stable")]
    codes, first = np.unique(gcode[sel], return_index=True)
    groups: dict[tuple, np.ndarray] = {}
    for c, idx in zip(codes.tolist(), np.split(sel, first[1:]) if len(sel) else [], strict=True):
        groups[(c // len(_CLASSES) // nb, c // len(_CLASSES) % nb, _CLASSES[c % len(_CLASSES)])] = idx
    # junction nodes: shared by several groups, or touching >= 3 bodies
    ncode = nb * nb * len(_CLASSES)
    node_gc = np.unique(he[sel].ravel() * ncode + np.repeat(gcode[sel], 2))
    ngroups = np.bincount(node_gc // ncode, minlength=len(V))
    vbk = np.unique(um.faces.ravel() * nb + np.repeat(tb, 3))
    nbodies = np.bincount(vbk // nb, minlength=len(V))
    stops = set(np.flatnonzero((ngroups > 1) | ((nbodies >= 3) & (ngroups > 0))).tolist())
    corner_nodes: dict[tuple, set[int]] = defaultdict(set)
    for g, idx in groups.items():
        if g[2] == "corner":
            corner_nodes[g[:2]].update(np.unique(he[idx]).tolist())

    raw = []  # (group, P, NA_seg, NB_seg, closed, ends, corners)
    for g in sorted(groups):
        idx = groups[g]
        seg = he[idx]
        for run in _chain(seg, stops, g):
            sidx = idx[run.segs]
            P = V[run.nodes]
            # orient segment normals: for body pairs by body; for creases the face left of travel
            if g[2] == "crease":
                fwd = he[sidx, 0] == np.asarray(run.nodes[: len(sidx)])
                NA = np.where(fwd[:, None], nA[sidx], nB[sidx])
                NB = np.where(fwd[:, None], nB[sidx], nA[sidx])
            else:
                NA = np.where(a_is_A[sidx][:, None], nA[sidx], nB[sidx])
                NB = np.where(a_is_A[sidx][:, None], nB[sidx], nA[sidx])
            if g[2] == "flush" and not run.closed:
                cn = corner_nodes.get(g[:2], set())
                if run.nodes[0] in cn and run.nodes[-1] in cn:
                    continue  # the flush end of a T / corner / lap joint
            for piece in _split(P, NA, NB, run.closed, corner_angle, flip_angle):
                raw.append((g, *piece))

    pair_source: dict[tuple[int, int], str] = {}
    seams = []
    for g, P, NAs, NBs, closed, ends, corners in raw:
        seglen = np.linalg.norm((np.roll(P, -1, axis=0) - P)[: len(P) if closed else len(P) - 1], axis=1)
        L = float(seglen.sum())
        if L < min_length or len(P) < 2:
            continue
        ia, ib, c = g
        if c == "crease":
            source = "crease"
        else:
            if (ia, ib) not in pair_source:
                pair_source[(ia, ib)] = _pair_source(um.manifolds[ia], um.manifolds[ib])
            source = pair_source[(ia, ib)]
        if source not in sources:
            continue
        NA, NB = _node_normals(NAs, closed), _node_normals(NBs, closed)
        opening = np.pi - _angle(NAs, NBs)
        spread_a = float(_angle(NA, np.broadcast_to(_unit(NA.mean(0)), NA.shape)).max())
        spread_b = float(_angle(NB, np.broadcast_to(_unit(NB.mean(0)), NB.shape)).max())
        if c == "flush":
            kind = "butt"
        elif float(np.average(opening, weights=seglen)) < groove_angle:
            kind = "groove"
        elif spread_a > _SADDLE_SPREAD and spread_b > _SADDLE_SPREAD and not corners:
            kind = "saddle"
        else:
            kind = "fillet"
        if kinds is not None and kind not in kinds:
            continue
        P, NA, NB, SA, SB, ends, corners = _orient(P, NA, NB, NAs, NBs, closed, ends, corners)
        corners = _corners(P, closed)
        seams.append(
            (
                ia,
                ib,
                SOURCES.index(source),
                _key(P[0]),
                kind,
                source,
                P,
                NA,
                NB,
                closed,
                L,
                ends,
                corners,
                SA,
                SB,
            )
        )
    seams.sort(key=lambda s: (s[0], s[1], s[2], tuple(-x for x in s[3])))
    out = []
    count: dict[tuple[int, int], int] = defaultdict(int)
    for ia, ib, _, _, kind, source, P, NA, NB, closed, L, ends, corners, SA, SB in seams:
        count[(ia, ib)] += 1
        a, b = names[ia], names[ib]
        name = f"{a}_crease_{count[(ia, ib)]}" if source == "crease" else f"{a}_{b}_{count[(ia, ib)]}"
        out.append(
            DetectedSeam(
                name,
                kind,
                (a, b),
                source,
                P,
                NA,
                NB,
                bool(closed),
                L,
                tuple(float(x) for x in corners),
                tuple(None if x is None else float(x) for x in ends),
                SA,
                SB,
            )
        )
    return tuple(out)


@dataclass(frozen=True)
class MeshBody:
    """A named closed mesh: vertices (V, 3) [m] in the world frame, faces (F, 3); what detection reads."""

    name: str
    vertices: np.ndarray
    faces: np.ndarray


def solid_bodies(solids: Sequence[Solid], source=None) -> tuple[MeshBody, ...]:
    """A cell's solids as closed meshes in the world frame (primitives meshed as the planner meshes them).

    Raises:
        MeshError: a mesh solid manifold3d does not accept (names ``source``, the spec).
    """
    out = []
    for solid in solids:
        mesh = solid_manifold(solid, source).to_mesh64()
        out.append(MeshBody(solid.name, np.asarray(mesh.vert_properties)[:, :3], np.asarray(mesh.tri_verts)))
    return tuple(out)


__all__ = [
    "KINDS",
    "SOURCES",
    "DetectedSeam",
    "MeshBody",
    "UnionMesh",
    "detect_joints",
    "solid_bodies",
    "unite_bodies",
]
