"""Conservative vectorised distance bounds in front of the exact (coal) collision check.

:class:`Broadphase` decides, for a batch of configurations Q (M, 6) [rad] at once in numpy, the
``classify`` code of every configuration whose code is *certain* from cheap distance bounds, and
leaves the others (:data:`UNDECIDED`) to the exact check. It never decides differently from the
exact check: every bound below is a rigorous lower (and, where used, upper) bound on the distance
coal computes, and a pair is called free (colliding) only when its lower (upper) bound clears the
pair's clearance by :data:`TOL`.

Model
-----
* every robot/tool primitive is its segment ``p0``-``p1`` with radius ``r`` (a capsule; a sphere is a
  zero-length segment; a cylinder is contained in the capsule of the same segment and radius, so its
  capsule distance is a lower bound only and a cylinder never makes a pair *certainly* colliding,
  except against halfspaces, where its lowest point is exact);
* primitive poses: the joint-origin chain of the robot (``T_base_link_base``, ``joint_origins``),
  vectorised as in :mod:`pipeline.robot.chain`, with one fixed transform per primitive from its
  chain frame to the primitive (computed at construction); the segment ends it gives are checked
  against pinocchio's placements at random configurations (:class:`Unsupported` if they differ by
  more than 1e-9 m, e.g. a model whose joints are not the chain's: the world then uses coal only);
* pair bounds: halfspaces exact (signed heights of the segment ends); self pairs and environment
  spheres/capsules the exact segment-segment distance; environment cylinders the capsule bound and
  the two cap planes; boxes the six face planes (lower) and the point-box distance of the ends and
  the midpoint (upper); meshes a :class:`DistanceGrid` pair (coarse, far reaching; fine, near the
  surface) of the triangle *surface* (the exact check tests the surface, not the solid) plus the
  mesh's bounding box, evaluated by bisecting each segment (:func:`_segment_grid_bounds`); the grids
  are built in the mesh's own frame when a query first reaches the mesh (tens of ms) and cached by
  mesh content (a moved part reuses them).

Decision (the same order as the exact check): the exact check reports the first *group* (a
``classify`` code, in evaluation order) that has a colliding pair. Going through the groups in that
order, a configuration is decided as soon as a group is certainly colliding (its code) while every
earlier group was certainly free; it is FREE when every group is certainly free; otherwise undecided.
Groups are evaluated lazily, only for the configurations still open.
"""

from __future__ import annotations

import hashlib
import time
from collections import OrderedDict
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from pipeline.geometry.shapes import Shape
from pipeline.robot.description import LinkShape
from pipeline.robot.model import Robot

UNDECIDED = -1
"""Code of a configuration the bounds cannot decide (the exact check must)."""
TOL = 1e-5
"""Safety band [m] around every clearance: bounds within it decide nothing (coal's GJK tolerance)."""
_SELF = 1
_ENV0 = 2


class Unsupported(ValueError):
    """The robot's pinocchio model does not follow its joint-origin chain (no broadphase for it)."""


# ---- geometry kernels ------------------------------------------------------------------------------


def _dot(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Dot product over the first axis (components first): (3, ...) x (3, ...) -> (...)."""
    return u[0] * v[0] + u[1] * v[1] + u[2] * v[2]


def _segdist(p0: np.ndarray, p1: np.ndarray, q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
    """:func:`segment_distance` on components-first arrays (3, ...) -> (...)."""
    d1, d2, r = p1 - p0, q1 - q0, p0 - q0
    a, e, f = _dot(d1, d1), _dot(d2, d2), _dot(d2, r)
    c, b = _dot(d1, r), _dot(d1, d2)
    eps = 1e-18
    a_ok, e_ok = a > eps, e > eps
    a_s, e_s = np.where(a_ok, a, 1.0), np.where(e_ok, e, 1.0)
    den = a * e - b * b
    den_ok = den > 1e-18 * np.maximum(a * e, eps)
    s = np.where(den_ok, np.clip((b * f - c * e) / np.where(den_ok, den, 1.0), 0.0, 1.0), 0.0)
    t = (b * s + f) / e_s
    s = np.where(t < 0.0, np.clip(-c / a_s, 0.0, 1.0), np.where(t > 1.0, np.clip((b - c) / a_s, 0.0, 1.0), s))
    t = np.clip(t, 0.0, 1.0)
    # degenerate segments: p a point -> s = 0, t = clip(f / e); q a point -> t = 0, s = clip(-c / a)
    s = np.where(a_ok, np.where(e_ok, s, np.clip(-c / a_s, 0.0, 1.0)), 0.0)
    t = np.where(e_ok, np.where(a_ok, t, np.clip(f / e_s, 0.0, 1.0)), 0.0)
    diff = r + s * d1 - t * d2
    return np.sqrt(_dot(diff, diff))


def segment_distance(p0: np.ndarray, p1: np.ndarray, q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
    """Exact distance between segments p0-p1 and q0-q1, broadcast over leading axes (..., 3) -> (...).

    Ericson, Real-Time Collision Detection 5.1.9, vectorised; zero-length segments (points) included.
    """
    mv = [np.moveaxis(np.asarray(x, dtype=float), -1, 0) for x in (p0, p1, q0, q1)]
    return _segdist(*mv)


def surface_samples(tri: np.ndarray, spacing: float) -> tuple[np.ndarray, float]:
    """Points on triangles (T, 3, 3) [m] covering them: every surface point is within ``cover`` of one.

    Each triangle is sampled on a fan grid from the vertex opposite its shortest edge: rows along the
    two long edges every <= spacing / 2, columns across every <= spacing / 2, so that a sliver costs
    length / spacing rows of a few points, not (length / spacing)^2. Every grid cell is two triangles
    with edges <= spacing, whose vertices cover them within spacing / sqrt(3) (the covering radius of
    a triangle by its vertices is at most its longest edge / sqrt(3)).

    Returns:
        samples (S, 3) float32 [m] and cover [m].
    """
    e = np.stack([np.linalg.norm(tri[:, (k + 2) % 3] - tri[:, (k + 1) % 3], axis=1) for k in range(3)], 1)
    k0 = e.argmin(axis=1)  # vertex k0 is opposite its shortest edge
    i = np.arange(len(tri))
    v0, v1, v2 = tri[i, k0], tri[i, (k0 + 1) % 3], tri[i, (k0 + 2) % 3]
    e1, e2 = v1 - v0, v2 - v0
    half = 0.5 * spacing
    ns = np.maximum(1, np.ceil(np.maximum(np.linalg.norm(e1, axis=1), np.linalg.norm(e2, axis=1)) / half))
    nt = np.maximum(1, np.ceil(np.linalg.norm(e2 - e1, axis=1) / half))
    ns, nt = ns.astype(np.int64), nt.astype(np.int64)
    counts = (ns + 1) * (nt + 1)
    local = np.arange(int(counts.sum())) - np.repeat(np.cumsum(counts) - counts, counts)
    si, ti = np.divmod(local, np.repeat(nt + 1, counts))
    s_ = (si / np.repeat(ns, counts)).astype(np.float32)
    t_ = (ti / np.repeat(nt, counts)).astype(np.float32)
    beta = s_ * t_
    alpha = s_ - beta  # s (1 - t)
    f32 = np.float32
    pts = np.repeat(v0.astype(f32), counts, axis=0)
    pts += alpha[:, None] * np.repeat(e1.astype(f32), counts, axis=0)
    pts += beta[:, None] * np.repeat(e2.astype(f32), counts, axis=0)
    # cell sides: along a row <= max(|e1|, |e2|) / ns, across <= |e2 - e1| / nt; diagonal <= their sum
    a = np.maximum(np.linalg.norm(e1, axis=1), np.linalg.norm(e2, axis=1)) / ns
    b = np.linalg.norm(e2 - e1, axis=1) / nt
    # + float32 rounding of the samples (<= 1e-7 relative, a few 1e-7 m at most)
    cover = float((a + b).max()) / np.sqrt(3.0) + 1e-6 if len(tri) else 0.0
    return pts, cover


def _windowed_edt(marked: np.ndarray, K: int) -> np.ndarray:
    """Euclidean distance [cells] from every node to the nearest marked node, exact where < K.

    Returns float32 of ``marked.shape``: the exact distance where that is < K, a value >= K elsewhere
    (so ``min(edt, K)`` is a lower bound and ``edt < K`` is exact). Separable: an exact pass along
    axis 0 (capped at K + 1), then windowed (|offset| <= K) min-plus passes along axes 1 and 2, in
    uint16 squared cells.
    """
    n0 = marked.shape[0]
    ar = np.arange(n0, dtype=np.int32)[:, None, None]
    big = np.int32(1 << 30)
    fwd = np.maximum.accumulate(np.where(marked, ar, -big), axis=0)
    bwd = np.minimum.accumulate(np.where(marked, ar, big)[::-1], axis=0)[::-1]
    d0 = np.minimum(np.minimum(ar - fwd, bwd - ar), K + 1).astype(np.uint16)
    f = d0 * d0  # squared distances in cells, <= (K + 1)^2 throughout: uint16 (K <= 180)
    tmp = np.empty_like(f)
    for axis in (1, 2):
        g = f.copy()
        n = f.shape[axis]
        for s in range(1, min(K, n - 1) + 1):
            lo = [slice(None)] * 3
            hi = [slice(None)] * 3
            lo[axis], hi[axis] = slice(s, None), slice(None, -s)
            lo_t, hi_t = tuple(lo), tuple(hi)
            s2 = np.uint16(s * s)
            t = tmp[lo_t]
            np.add(f[hi_t], s2, out=t)
            np.minimum(g[lo_t], t, out=g[lo_t])
            np.add(f[lo_t], s2, out=t)
            np.minimum(g[hi_t], t, out=g[hi_t])
        f = g
    return np.sqrt(f.astype(np.float32))


@dataclass(frozen=True)
class DistanceGrid:
    """Bounds on the distance to a triangle surface, on a regular grid (axis aligned in the mesh frame).

    Built from surface samples (:func:`surface_samples`, every surface point within ``cover`` of
    one), each marked at its nearest node (within ``snap``), and the windowed Euclidean distance
    transform (EDT) of the marked nodes (exact below ``K`` cells). For any point x and any node g:
    ``d(x) >= lower[g] - |x - g|`` and, where ``upper[g]`` is finite, ``d(x) <= upper[g] + |x - g|``
    (the distance is 1-Lipschitz).

    Attributes:
        origin: position of node (0, 0, 0) (3,) [m].
        h: node spacing [m].
        shape: nodes per axis (3,).
        lower: lower bounds at the nodes (nx, ny, nz) float32 [m]: min(EDT, K h) - cover - snap.
        upper: upper bounds at the nodes (nx, ny, nz) float32 [m]: EDT + snap, inf at or beyond K h.
        reach: K h [m]: the lower bound saturates at ``reach - cover - snap``.
        saturation: the largest lower bound of any node [m] (a point's bound never exceeds it).
    """

    origin: np.ndarray
    h: float
    shape: tuple[int, int, int]
    lower: np.ndarray
    upper: np.ndarray
    reach: float
    saturation: float

    @staticmethod
    def build(samples: np.ndarray, cover: float, h: float, pad: float) -> DistanceGrid:
        """Grid of spacing ``h`` [m] over the samples' (S, 3) [m] box padded by ``pad`` [m].

        Args:
            samples: surface points (:func:`surface_samples`).
            cover: their covering radius [m] (every surface point is within ``cover`` of a sample).
            h: node spacing [m].
            pad: padding of the box [m]; also the reach of the exact distance transform.
        """
        lo = samples.min(axis=0).astype(float) - pad
        hi = samples.max(axis=0).astype(float) + pad
        shape = tuple(int(n) for n in np.ceil((hi - lo) / h).astype(int) + 1)
        f = (samples - lo.astype(np.float32)) * np.float32(1.0 / h)
        idx = np.rint(f)
        f -= idx
        snap = float(np.sqrt(np.einsum("ij,ij->i", f, f).max())) * h + 1e-6
        ii = idx.astype(np.intp)
        marked = np.zeros(shape, dtype=bool)
        marked[ii[:, 0], ii[:, 1], ii[:, 2]] = True
        K = min(int(np.ceil(pad / h)), 180)
        edt = _windowed_edt(marked, K)
        # float32 storage: shifted by 1e-6 m outwards to stay bounds after rounding
        lower = np.minimum(edt, np.float32(K)) * np.float32(h) - np.float32(cover + snap + 1e-6)
        upper = np.where(edt < K, edt * np.float32(h) + np.float32(snap + 1e-6), np.float32(np.inf))
        for a in (lower, upper):
            a.flags.writeable = False
        return DistanceGrid(
            origin=lo,
            h=float(h),
            shape=shape,
            lower=lower,
            upper=upper,
            reach=K * h,
            saturation=float(lower.max()),
        )

    def bounds(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper bounds (...,) [m] on the surface distance of points X (..., 3) [m]."""
        f = (X - self.origin) / self.h
        idx = np.rint(f)
        np.clip(idx, 0, np.array(self.shape) - 1, out=idx)
        gap = np.sqrt(np.einsum("...i,...i->...", f - idx, f - idx)) * self.h
        ii = idx.astype(np.intp)
        lin = (ii[..., 0] * self.shape[1] + ii[..., 1]) * self.shape[2] + ii[..., 2]
        return self.lower.ravel()[lin] - gap, self.upper.ravel()[lin] + gap


_GRID_CACHE: OrderedDict[tuple, tuple[DistanceGrid, DistanceGrid]] = OrderedDict()
_GRID_CACHE_SIZE = 8


def mesh_grids(triangles: np.ndarray, reach: float) -> tuple[DistanceGrid, DistanceGrid]:
    """(coarse, fine) :class:`DistanceGrid` of a triangle surface (T, 3, 3) [m] (its own frame), cached.

    The coarse grid reaches ``reach`` [m] from the surface (spacing >= 8 mm, <= 0.5 M nodes); the fine
    one 30 mm (spacing >= 4 mm, <= 1.5 M nodes; 3 mm decided no more tee candidates and cost twice the
    build time). Both come from one surface sampling at the fine spacing. Cached by content (the
    last few meshes), so worlds rebuilt around the same part (moved: ``seamplan place``; other margins;
    pickling) reuse them.
    """
    tri = np.ascontiguousarray(triangles, dtype=float)
    key = (hashlib.sha1(tri.tobytes()).hexdigest(), round(reach, 6))
    if key in _GRID_CACHE:
        _GRID_CACHE.move_to_end(key)
        return _GRID_CACHE[key]
    ext = tri.reshape(-1, 3).max(axis=0) - tri.reshape(-1, 3).min(axis=0)

    def spacing(pad: float, h_min: float, n_max: float) -> float:
        h = h_min
        while np.prod(np.ceil((ext + 2 * pad) / h) + 1) > n_max:
            h *= 1.1
        return h

    h_c = spacing(reach, 0.008, 0.5e6)
    h_f = spacing(0.03, 0.004, 1.5e6)
    samples, cover = surface_samples(tri, h_f)  # one sampling for both grids
    coarse = DistanceGrid.build(samples, cover, h_c, reach + 2 * h_c)
    fine = DistanceGrid.build(samples, cover, h_f, 0.03)
    _GRID_CACHE[key] = (coarse, fine)
    while len(_GRID_CACHE) > _GRID_CACHE_SIZE:
        _GRID_CACHE.popitem(last=False)
    return coarse, fine


def _segment_grid_bounds(
    grids: tuple[DistanceGrid, DistanceGrid],
    a: np.ndarray,
    b: np.ndarray,
    L: np.ndarray,
    thr: np.ndarray,
    box: tuple[np.ndarray, np.ndarray],
) -> tuple[np.ndarray, np.ndarray]:
    """Bounds on (surface distance - thr) of segments a-b (T, 3) [m] of lengths L (T,), by bisection.

    A piece of a segment with centre c and half-length l is at least ``lower(c) - l`` from the
    surface (``lower(c)``: the grid's bound, at least the distance to the mesh box ``box`` = (lo, hi)).
    A piece whose bound does not clear ``thr`` (T,) [m] is halved on the coarse grid down to
    l <= h_coarse / 2, then handed to the fine grid (if that one reaches far enough for ``thr``) and
    halved down to l <= h_fine / 2; failing there, its segment has no bound. A segment is certainly
    closer than ``thr`` where a grid's upper bound at a piece centre is below it.

    Returns:
        lb (T,): a lower bound where every piece cleared it, else -inf; ub (T,): an upper bound
        (inf where none was found) [m], both minus ``thr``.
    """
    T = len(a)
    lb = np.full(T, np.inf)
    ub = np.full(T, np.inf)
    done = np.zeros(T, dtype=bool)  # a piece failed for good, or certainly hit: stop
    lo, hi = box
    d = b - a
    fine_reach = grids[1].saturation  # the fine bound never exceeds this
    pieces: list = [(np.arange(T), np.full(T, 0.5), np.full(T, 0.5)), None]  # per grid: rows, centres, halves
    while pieces[0] is not None or pieces[1] is not None:
        nxt: list = [None, None]
        for level, grid in enumerate(grids):
            if pieces[level] is None:
                continue
            row, tc, hp = pieces[level]
            keep = ~done[row]
            row, tc, hp = row[keep], tc[keep], hp[keep]
            if not len(row):
                continue
            X = a[row] + tc[:, None] * d[row]
            low, up = grid.bounds(X)
            if level == 0:
                low = np.maximum(low, np.linalg.norm(np.maximum(np.maximum(lo - X, X - hi), 0.0), axis=-1))
            half_len = hp * L[row]
            t = thr[row]
            lbp = low - half_len - t
            ok = lbp > TOL
            np.minimum.at(lb, row[ok], lbp[ok])
            np.minimum.at(ub, row, up - t)
            done[row[up - t < -TOL]] = True
            bad = ~ok
            split = bad & (half_len > 0.5 * grid.h)
            if level == 0:
                hand = bad & ~split & (t + 0.5 * grids[1].h < fine_reach)  # the fine grid may clear it
                done[row[bad & ~split & ~hand]] = True
                _append(nxt, 1, row[hand], tc[hand], hp[hand])
            else:
                done[row[bad & ~split]] = True
            r2, t2, h2 = row[split], tc[split], 0.5 * hp[split]
            _append(
                nxt,
                level,
                np.concatenate([r2, r2]),
                np.concatenate([t2 - h2, t2 + h2]),
                np.concatenate([h2, h2]),
            )
        pieces = nxt
    lb[done] = -np.inf  # some piece did not clear: no bound for the whole segment
    return lb, ub


def _append(store: list, level: int, row: np.ndarray, tc: np.ndarray, hp: np.ndarray) -> None:
    """Add pieces (rows, centres, half-lengths) to ``store[level]``."""
    if not len(row):
        return
    if store[level] is None:
        store[level] = (row, tc, hp)
    else:
        r0, t0, h0 = store[level]
        store[level] = (np.concatenate([r0, row]), np.concatenate([t0, tc]), np.concatenate([h0, hp]))


# ---- the broadphase --------------------------------------------------------------------------------


@dataclass(frozen=True)
class _Group:
    """One ``classify`` code's pairs: kind ``self`` / ``halfspace`` / ``sphere`` ... / ``mesh``."""

    code: int
    kind: str
    a: np.ndarray  # primitive indices (n,)
    b: np.ndarray  # self: primitive indices (n,); env: unused (empty)
    clearance: float
    env: int  # environment index k (-1 for self)
    idx: np.ndarray  # positions of the group's pairs in the constructor's pair list (n,)


def _chain_frames(T0: np.ndarray, origins: np.ndarray, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rotations (M, 7, 3, 3) and origins (M, 7, 3) of base_link (frame 0) and chain frames 1..6."""
    M = Q.shape[0]
    R_all = np.empty((M, 7, 3, 3))
    t_all = np.empty((M, 7, 3))
    R_all[:, 0] = np.eye(3)
    t_all[:, 0] = 0.0
    c, s = np.cos(Q), np.sin(Q)
    R = np.broadcast_to(T0[:3, :3], (M, 3, 3))
    t = np.broadcast_to(T0[:3, 3], (M, 3))
    for j in range(6):
        Oj = origins[j] if j else T0 @ origins[0]
        if j:
            t = t + R @ Oj[:3, 3]
            R = R @ Oj[:3, :3]
        else:
            R = np.broadcast_to(Oj[:3, :3], (M, 3, 3))
            t = np.broadcast_to(Oj[:3, 3], (M, 3))
        x, y = R[:, :, 0], R[:, :, 1]
        Rn = np.empty((M, 3, 3))
        Rn[:, :, 0] = c[:, j, None] * x + s[:, j, None] * y
        Rn[:, :, 1] = c[:, j, None] * y - s[:, j, None] * x
        Rn[:, :, 2] = R[:, :, 2]
        R = Rn
        R_all[:, j + 1] = R
        t_all[:, j + 1] = t
    return R_all, t_all


class Broadphase:
    """Vectorised conservative ``classify`` (see the module docstring).

    Attributes:
        n_prims: number of robot/tool primitives P.
        grids: (coarse, fine) :class:`DistanceGrid` per mesh environment shape index k.
        build_seconds: construction time [s], without the mesh grids.
        grid_seconds: time spent building mesh grids [s]; a mesh's grids are built when a query first
            reaches its pairs (a world only asked single configurations never pays them), and are
            cached by content across worlds.
    """

    def __init__(
        self,
        robot: Robot,
        prims: Sequence[LinkShape],
        shapes: Sequence[Shape],
        pairs: Sequence[tuple[int, int, int]],
        margin: float,
        self_margin: float,
    ) -> None:
        """Prepare frames, pair groups and mesh grids.

        Args:
            robot: the robot (chain and pinocchio model).
            prims: every checked primitive (robot link shapes, then tool shapes in ``tool0``), index p.
            shapes: environment shapes (world frame), index k.
            pairs: checked pairs in evaluation order: ``(p, p2, SELF)`` or ``(p, k, ENV0 + k)``.
            margin: environment clearance [m].
            self_margin: self-pair clearance [m].

        Raises:
            Unsupported: the pinocchio model does not match the chain (primitive poses differ).
        """
        t_start = time.perf_counter()
        model, data = robot.model, robot.model.createData()
        self._T0 = np.asarray(robot.T_base_link_base, dtype=float)
        self._origins = np.asarray(robot.joint_origins, dtype=float)
        P = len(prims)
        self.n_prims = P
        frame = np.zeros(P, dtype=np.int64)
        X = np.zeros((P, 4, 4))
        rng = np.random.default_rng(12345)
        Qt = rng.uniform(-np.pi, np.pi, size=(3, 6))
        Rt, tt = _chain_frames(self._T0, self._origins, Qt[:1])
        T_link_shape = [s.T_link_shape for s in prims]
        fids = [robot.frame_id(s.link) for s in prims]
        oMf = []
        for q in Qt:
            pin.framesForwardKinematics(model, data, q)
            oMf.append([data.oMf[f].homogeneous @ T for f, T in zip(fids, T_link_shape, strict=True)])
        for p, s in enumerate(prims):
            j = int(model.frames[fids[p]].parentJoint)
            if not 0 <= j <= 6:
                raise Unsupported(f"primitive {s.full_name}: parent joint {j} is not a chain joint")
            frame[p] = j
            Tj = np.eye(4)
            Tj[:3, :3], Tj[:3, 3] = Rt[0, j], tt[0, j]
            X[p] = np.linalg.solve(Tj, oMf[0][p])  # chain frame j -> primitive (checked below)
        half = np.array([0.5 * s.length for s in prims])
        # segment ends in their chain frames: the primitive frame's z axis through its origin
        self._frame = frame
        self._a = X[:, :3, 3] - half[:, None] * X[:, :3, 2]
        self._b = X[:, :3, 3] + half[:, None] * X[:, :3, 2]
        self._r = np.array([s.radius for s in prims])
        self._cyl = np.array([s.kind == "cylinder" for s in prims])
        self._len = 2.0 * half
        ends = np.concatenate([self._a, self._b])
        self._ends_h = np.hstack([ends, np.ones((2 * P, 1))])
        f2 = np.concatenate([frame, frame])
        self._ends_on = [np.flatnonzero(f2 == j) for j in range(7)]
        self._OT0 = (self._T0 @ self._origins[0])[:3, :].T.copy()  # (4, 3): columns of the first origin
        self._OT = self._origins.transpose(0, 2, 1).copy()
        self._half = half
        # the runtime FK (segments) against pinocchio at the test configurations
        A, B = self.segments(Qt)  # (M, P, 3)
        for i in range(len(Qt)):
            T = np.stack(oMf[i])  # (P, 4, 4) primitive frames
            err = max(
                np.abs(A[i] - (T[:, :3, 3] - half[:, None] * T[:, :3, 2])).max(),
                np.abs(B[i] - (T[:, :3, 3] + half[:, None] * T[:, :3, 2])).max(),
            )
            if err > 1e-9:
                raise Unsupported(f"the chain FK of the primitives differs from pinocchio by {err:.2e} m")

        # ---- groups in evaluation order ------------------------------------------------------------
        by_code: dict[int, list[tuple[int, int, int]]] = {}
        for i, (a, b, code) in enumerate(pairs):
            by_code.setdefault(int(code), []).append((int(a), int(b), i))
        self.n_pairs = len(pairs)
        self._mesh_tri: dict[int, np.ndarray] = {}  # triangles (T, 3, 3) of mesh shapes, shape frame
        self._grids: dict[int, tuple[DistanceGrid, DistanceGrid]] = {}
        self._reach = (float(self._r.max()) if P else 0.0) + float(margin) + 0.03
        self._env: dict[int, dict] = {}
        groups: list[_Group] = []
        for code, lst in by_code.items():
            a = np.array([x for x, _, _ in lst], dtype=np.int64)
            b = np.array([y for _, y, _ in lst], dtype=np.int64)
            idx = np.array([i for _, _, i in lst], dtype=np.int64)
            if code == _SELF:
                groups.append(_Group(code, "self", a, b, float(self_margin), -1, idx))
                continue
            k = code - _ENV0
            sh = shapes[k]
            T = np.asarray(sh.T_world_shape, dtype=float)
            R, c = T[:3, :3], T[:3, 3]
            info: dict = {}
            if sh.kind == "halfspace":
                info = {"n": R[:, 2].copy(), "off": float(R[:, 2] @ c)}
            elif sh.kind == "sphere":
                info = {"c0": c.copy(), "c1": c.copy(), "R": float(sh.radius)}
            elif sh.kind in ("capsule", "cylinder"):
                u = R[:, 2].copy()
                info = {"c0": c - 0.5 * sh.length * u, "c1": c + 0.5 * sh.length * u, "R": float(sh.radius)}
                info["u"], info["c"], info["half"] = u, c.copy(), 0.5 * sh.length
            elif sh.kind == "box":
                info = {"R": R.copy(), "c": c.copy(), "e": 0.5 * np.asarray(sh.size, dtype=float)}
            elif sh.kind == "mesh":  # grids in the shape's own frame: a moved part reuses them
                v = np.asarray(sh.vertices, dtype=float)
                self._mesh_tri[k] = v[np.asarray(sh.faces, dtype=np.int64)]
                info = {"lo": v.min(axis=0), "hi": v.max(axis=0), "RT": R.T.copy(), "c": c.copy()}
            self._env[k] = info
            groups.append(_Group(code, sh.kind, a, np.zeros(0, dtype=np.int64), float(margin), k, idx))
        self._groups = groups
        self.build_seconds = time.perf_counter() - t_start
        self.grid_seconds = 0.0

    # ---- per-configuration geometry ---------------------------------------------------------------
    def _ends(self, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World segment ends A, B (3, P, M) [m] (components first) for Q (M, 6) [rad].

        The chain as in :mod:`pipeline.robot.chain`: the frame kept as four (3, M) columns, each joint
        origin one (4, 4) x (4, 3M) product, each Rz(q) a few vector operations; the ends of the
        primitives on frame j are one (n_j, 4) x (4, 3M) product.
        """
        Qa = np.asarray(Q, dtype=float)
        M = Qa.shape[0]
        P = self.n_prims
        out = np.empty((2 * P, 3, M))
        H = self._ends_h  # (2P, 4) homogeneous ends in their chain frames
        on0 = self._ends_on[0]
        if len(on0):
            out[on0] = H[on0, :3, None]
        c, s = np.cos(Qa.T), np.sin(Qa.T)
        S = np.empty((4, 3, M))
        S[:] = self._OT0[:, :, None]
        tmp = np.empty(M)
        for j in range(6):
            if j:
                S = (self._OT[j] @ S.reshape(4, 3 * M)).reshape(4, 3, M)
            x, y = S[0], S[1]  # right-multiplied by Rz(q_j)
            for r in range(3):
                np.multiply(s[j], x[r], out=tmp)
                x[r] *= c[j]
                x[r] += s[j] * y[r]
                y[r] *= c[j]
                y[r] -= tmp
            on = self._ends_on[j + 1]
            if len(on):
                out[on] = (H[on] @ S.reshape(4, 3 * M)).reshape(len(on), 3, M)
        W = np.ascontiguousarray(out.transpose(1, 0, 2))
        return W[:, :P], W[:, P:]

    def segments(self, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World segment ends A, B (M, P, 3) [m] of every primitive for Q (M, 6) [rad]."""
        A, B = self._ends(Q)
        return A.transpose(2, 1, 0), B.transpose(2, 1, 0)

    def _group_bounds(self, g: _Group, A: np.ndarray, B: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper bounds (n, m) [m] on (distance - clearance) of the group's n pairs.

        A, B: segment ends (3, P, m) of the m configurations (components first).
        """
        Aa, Ba = A[:, g.a], B[:, g.a]  # (3, n, m)
        ra, cyl = self._r[g.a, None], self._cyl[g.a, None]
        inf = np.inf
        if g.kind == "self":
            Ab, Bb = A[:, g.b], B[:, g.b]
            # bounding spheres first (centre distance - half lengths - radii), exact where they touch
            dc = 0.5 * (Aa + Ba - Ab - Bb)
            lb = (
                np.sqrt(_dot(dc, dc))
                - (self._half[g.a] + self._half[g.b] + self._r[g.a] + self._r[g.b])[:, None]
            )
            lb -= g.clearance
            ub = np.full_like(lb, inf)
            pi, ci = np.nonzero(lb <= TOL)
            if len(ci):
                d = _segdist(Aa[:, pi, ci], Ba[:, pi, ci], Ab[:, pi, ci], Bb[:, pi, ci])
                d -= (self._r[g.a] + self._r[g.b])[pi] + g.clearance
                lb[pi, ci] = d
                ub[pi, ci] = np.where((self._cyl[g.a] | self._cyl[g.b])[pi], inf, d)
            return lb, ub
        e = self._env[g.env]
        if g.kind == "halfspace":
            n = e["n"][:, None, None]
            ha, hb = _dot(Aa, n) - e["off"], _dot(Ba, n) - e["off"]
            # a capsule's lowest point: the lower end minus r; a cylinder's: minus r sin(angle to n)
            L = np.where(self._len[g.a] > 0, self._len[g.a], 1.0)[:, None]
            cosang = (hb - ha) / L
            rr = np.where(cyl, ra * np.sqrt(np.maximum(0.0, 1.0 - cosang**2)), ra)
            d = np.minimum(ha, hb) - rr - g.clearance
            return d, d
        if g.kind in ("sphere", "capsule", "cylinder"):
            d = _segdist(Aa, Ba, e["c0"][:, None, None], e["c1"][:, None, None]) - e["R"] - ra - g.clearance
            ub = np.where(cyl, inf, d)
            if g.kind == "cylinder":  # the capsule contains the cylinder; the cap planes bound it too
                u, c = e["u"][:, None, None], e["c"][:, None, None]
                sa, sb = _dot(Aa - c, u), _dot(Ba - c, u)
                cap = np.maximum(np.minimum(sa, sb) - e["half"], -np.maximum(sa, sb) - e["half"])
                d = np.maximum(d, cap - ra - g.clearance)
                ub = np.full_like(d, inf)
            return d, ub
        if g.kind == "box":
            c, RT, ext = e["c"][:, None, None], e["R"].T, e["e"][:, None, None]
            la = np.tensordot(RT, Aa - c, axes=1)  # ends in box coordinates (3, n, m)
            lb_ = np.tensordot(RT, Ba - c, axes=1)
            faces = np.maximum(np.minimum(la, lb_) - ext, -np.maximum(la, lb_) - ext)
            d = faces.max(axis=0) - ra - g.clearance
            ub = np.full_like(d, inf)
            pi, ci = np.nonzero(d <= TOL)
            if len(ci):  # upper bound: the box distance of the ends and the midpoint
                a, b = la[:, pi, ci], lb_[:, pi, ci]  # (3, t)
                pts = np.stack([a, b, 0.5 * (a + b)])  # (3 points, 3, t)
                gap = np.maximum(np.abs(pts) - e["e"][None, :, None], 0.0)
                dist = np.sqrt((gap * gap).sum(axis=1)).min(axis=0)
                ub[pi, ci] = np.where(self._cyl[g.a][pi], inf, dist - self._r[g.a][pi] - g.clearance)
            return d, ub
        return self._mesh_bounds(g, Aa, Ba)

    def _mesh_bounds(self, g: _Group, A: np.ndarray, B: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Mesh bounds (n, m): the box planes, then the grids (:func:`_segment_grid_bounds`) where open.

        A, B: the group's segment ends (3, n, m) in the world, taken to the mesh's own frame here.
        """
        e = self._env[g.env]
        lo, hi = e["lo"], e["hi"]
        c = e["c"][:, None, None]
        A, B = np.tensordot(e["RT"], A - c, axes=1), np.tensordot(e["RT"], B - c, axes=1)
        faces = np.maximum(np.minimum(A, B) - hi[:, None, None], lo[:, None, None] - np.maximum(A, B))
        r = self._r[g.a]
        lb = faces.max(axis=0) - r[:, None] - g.clearance
        ub = np.full_like(lb, np.inf)
        pi, ci = np.nonzero(lb <= TOL)  # (primitive, configuration) pairs still open
        if len(ci):
            a, b = np.ascontiguousarray(A[:, pi, ci].T), np.ascontiguousarray(B[:, pi, ci].T)
            lb_s, ub_s = _segment_grid_bounds(
                self.grids_of(g.env), a, b, self._len[g.a][pi], r[pi] + g.clearance, (lo, hi)
            )
            lb[pi, ci] = np.maximum(lb[pi, ci], lb_s)
            ub[pi, ci] = np.where(self._cyl[g.a][pi], np.inf, ub_s)
        return lb, ub

    def grids_of(self, k: int) -> tuple[DistanceGrid, DistanceGrid]:
        """(coarse, fine) grids of mesh shape k, built at first use (:func:`mesh_grids`, cached)."""
        if k not in self._grids:
            t0 = time.perf_counter()
            self._grids[k] = mesh_grids(self._mesh_tri[k], self._reach)
            self.grid_seconds += time.perf_counter() - t0
        return self._grids[k]

    @property
    def grids(self) -> dict[int, tuple[DistanceGrid, DistanceGrid]]:
        """(coarse, fine) grids per mesh shape index k (builds the missing ones)."""
        return {k: self.grids_of(k) for k in self._mesh_tri}

    def pair_bounds(self, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Bounds on (distance - clearance) [m] of every pair, (M, n_pairs) each, in pair-list order.

        ``lower <= coal distance - clearance <= upper`` where the exact distance is positive (a pair
        whose lower bound is > 0 is free; one whose upper bound is < 0 collides); -inf / inf: no bound.
        For tests and diagnostics: every group on every configuration, no early exit.
        """
        Qa = np.asarray(Q, dtype=float)
        A, B = self._ends(Qa)
        lo = np.full((Qa.shape[0], self.n_pairs), -np.inf)
        up = np.full((Qa.shape[0], self.n_pairs), np.inf)
        for g in self._groups:
            lb, ub = self._group_bounds(g, A, B)
            lo[:, g.idx], up[:, g.idx] = lb.T, ub.T
        return lo, up

    def classify(
        self, Q: np.ndarray, *, first_open: bool = False
    ) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
        """``classify`` codes (M,) int64 for Q (M, 6) [rad]; :data:`UNDECIDED` where bounds cannot tell.

        Args:
            Q: configurations (M, 6) [rad].
            first_open: also return, per configuration, the code of the first group the bounds left
                open (every earlier group is certainly free; -1 where decided).
        """
        Qa = np.asarray(Q, dtype=float)
        M = Qa.shape[0]
        out = np.full(M, UNDECIDED, dtype=np.int64)
        first = np.full(M, -1, dtype=np.int64)
        if M:
            A, B = self._ends(Qa)
            open_ = np.arange(M)
            for g in self._groups:
                if not len(open_):
                    break
                lb, ub = self._group_bounds(g, A, B)
                free = (lb > TOL).all(axis=0)
                hit = (ub < -TOL).any(axis=0)
                out[open_[hit]] = g.code
                first[open_[~free & ~hit]] = g.code
                keep = free & ~hit  # undecided ones stay UNDECIDED and leave the scan
                if not keep.all():
                    open_, A, B = open_[keep], A[:, :, keep], B[:, :, keep]
            out[open_] = 0
        return (out, first) if first_open else out


__all__ = ["TOL", "UNDECIDED", "Broadphase", "DistanceGrid", "Unsupported", "mesh_grids", "segment_distance"]
