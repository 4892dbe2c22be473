"""Seam curves and torch frames: boolean-intersection seams, plane sections of surfaces, waypoint paths.

Pipeline for intersection and surface seams:

1. **Polyline from provenance.** Intersection: the edges of the united mesh whose two triangles come
   from the two named solids. Surface: the plane section of the triangles that come from the named
   solid (so the parts of a section hidden inside another solid are not seams).
2. **Chain** the edges into ordered polylines (closed loops or open curves; one seam per piece,
   ``name#1``, ``name#2``, ... when there are several).
3. **Snap** each vertex onto the ANALYTIC surfaces (cylinder, sphere, box signed-distance functions;
   Gauss-Newton on 1-3 constraints), so the faceting of the mesh does not reach the curve. Mesh solids
   have no analytic surface: their points stay on the mesh and their normals are mesh face normals,
   smoothed along the curve (Gaussian-weighted local linear fit, sigma = 2 x median edge).
4. **Clip** by the optional half-spaces (``clip``), crossing points snapped onto curve and plane.
5. **Fit** an interpolating cubic spline (periodic for loops, chord-length parameter), build an arc
   length table (Gauss-Legendre), choose start and direction (rules below), **resample** uniformly in
   arc length with spacing <= ``process.spacing``. Loops repeat their first sample at ``s = length``.
6. **Torch frames**: z_tcp = -(n_a + n_b)/|n_a + n_b| (single surface: -n), x_tcp = the
   travel tangent projected perpendicular to z, y = z x x; then ``R = R0 @ Rx(work) @ Ry(travel)``
   (work angle about x_tcp, then travel angle about the new y_tcp: positive tilts z_tcp forward, i.e.
   push), and the TCP is moved back by ``process.standoff`` along the final -z_tcp. The TCP is the
   point that sits on the joint (a torch's wire tip: standoff 0, the TCP is the seam point); the
   stand-off is an extra distance for non-contact tools (scanner, camera).

Start/direction rules (documented in docs/spec.md): a loop runs counter-clockwise about the first world
axis among +z, +x, +y on which its area vector has at least 10 % of its length, and starts at its point
of largest x (ties: y, then z). An open curve starts at its end with the largest x (ties: y, z). A user
``start`` picks the nearest curve point (open curves: the nearest end); a user ``direction`` makes the
tangent at the start point along it (open curves without ``start``: the end-to-end chord). Several
pieces are ordered by their start points (descending x, then y, then z).

Waypoint seams (paper style): cubic (not-a-knot) position spline through the waypoints over a
chord-length parameter t in [0, 1], slerp orientation; ``samples`` uniform in t (as in the paper), or
uniform in arc length at ``process.spacing``. The poses are the TCP poses as given: no work/travel
angle, no stand-off.

Every :class:`Seam` keeps its curve, so :meth:`Seam.poses_at` evaluates the same spline and frames at
any arc length (the planner's local resampling).
"""

from __future__ import annotations

import copy
import math
from collections import defaultdict
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from pipeline.cell.model import Cell, SeamSpec, Solid
from pipeline.cell.workpiece import Workpiece
from pipeline.errors import SpecError
from pipeline.geometry.arrays import readonly
from pipeline.geometry.edges import chain_segments, paired_edges
from pipeline.geometry.spline import CubicSpline, PchipInterpolator, Slerp, linear_spline
from pipeline.geometry.transforms import rot_x, rot_y, rotation_angle
from pipeline.seams.detect import SOURCES, detect_joints, solid_bodies

_GL_X, _GL_W = np.polynomial.legendre.leggauss(3)
_SUB = 8  # arc-length table: sub-intervals per polyline interval


# ----------------------------------------------------------------------------------------------
# the Seam
# ----------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Seam:
    """A seam ready for the planner: ordered torch (TCP) poses with their arc length.

    Attributes:
        name: seam name (``saddle``, or ``saddle#1``, ``saddle#2`` for several pieces).
        s: arc length of each waypoint along the seam curve (N,) [m], from 0, increasing.
        T_world_tcp: torch TCP frames (N, 4, 4) [m], with work/travel angle and stand-off applied
            (waypoint seams: the poses as given); with standoff 0 the TCP is the seam point.
        points: points on the seam curve (N, 3) [m] (the joint: TCP + standoff * z_tcp).
        normals: outward surface normals at the points: (N, 2, 3) for an intersection (one per solid,
            in spec order), (N, 3) for a surface seam; for a waypoint seam -z_tcp (N, 3).
        closed: True for a loop (the last sample repeats the first, at s = length).
        kind: ``intersection``, ``surface`` or ``waypoints`` (an ``auto`` seam's pieces are
            ``intersection`` seams of the bodies they join).
        spec_name: the name of the seam in the spec (without ``#k``).
        solids: the solids this piece joins when they are not the spec seam's (``auto`` seams), else ().
        pivots: the corner pivots (s0, s1 [m], angle [rad]) of a seam with sharp corners: on
            [s0, s1] the TCP stays on the corner while the torch frame turns by the angle (``s``
            advances by ``angle * travel_speed / pivot_speed``: it is a path parameter, arc length
            plus pivots; see :attr:`weld_length`). Empty for a seam without corners.
        source: where the seam comes from: ``intersection``, ``surface``, ``waypoints`` for a seam
            named in the spec, the detection source (``contact``, ``intersection``, ``crease``) for
            an ``auto`` seam.
    """

    name: str
    s: np.ndarray
    T_world_tcp: np.ndarray
    points: np.ndarray
    normals: np.ndarray
    closed: bool
    kind: Literal["intersection", "surface", "waypoints"] = "intersection"
    spec_name: str = ""
    _curve: _Curve | _CornerCurve | _PathCurve | None = field(default=None, compare=False, repr=False)
    solids: tuple[str, ...] = ()
    pivots: tuple[tuple[float, float, float], ...] = ()
    source: str = ""

    def __post_init__(self) -> None:
        n = len(self.s)
        for k, shape in (("s", (n,)), ("T_world_tcp", (n, 4, 4)), ("points", (n, 3))):
            a = readonly(getattr(self, k), float)
            if a.shape != shape:
                raise ValueError(
                    f"pipeline.seams.extract.Seam {self.name}: {k} must be {shape}, got {a.shape}"
                )
            object.__setattr__(self, k, a)
        nr = readonly(self.normals, float)
        if nr.shape not in ((n, 3), (n, 2, 3)):
            raise ValueError(
                f"pipeline.seams.extract.Seam {self.name}: normals must be (N, 3) or (N, 2, 3), got "
                f"{nr.shape}"
            )
        object.__setattr__(self, "normals", nr)

    @property
    def length(self) -> float:
        """Length of the seam's path parameter [m]: its arc length plus its pivots (if any)."""
        return float(self.s[-1]) if len(self.s) else 0.0

    @property
    def weld_length(self) -> float:
        """Arc length of the joint [m] (:attr:`length` without the corner pivots)."""
        return self.length - sum(b - a for a, b, _ in self.pivots)

    @property
    def breaks(self) -> tuple[float, ...]:
        """Path parameters [m] where the poses are continuous but not smooth: the pivots' ends.

        Sorted; a loop's also one length later (where ``process.overlap`` welds its start again).
        """
        ends = sorted({x for a, b, _ in self.pivots for x in (a, b)})
        return tuple(ends + ([x + self.length for x in ends] if self.closed else []))

    def weld_measure(self, s0: float, s1: float) -> float:
        """Arc length [m] of the joint between path parameters s0 <= s1 [m] (pivots take none)."""
        inside = sum(max(0.0, min(s1, b) - max(s0, a)) for a, b, _ in self.pivots)
        return max(0.0, s1 - s0 - inside)

    def __len__(self) -> int:
        return len(self.s)

    def poses_at(self, s_query) -> np.ndarray:
        """TCP frames (K, 4, 4) at arc lengths ``s_query`` (K,) [m] from the same curve and frame rule.

        Loops wrap ``s`` modulo the length; open seams accept [0, length] (clipped within 1e-9 m).
        """
        return self.sample(s_query)[0]

    def sample(self, s_query) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """TCP frames (K, 4, 4), curve points (K, 3) [m] and normals at arc lengths (K,) [m]."""
        if self._curve is None:
            raise ValueError(f"pipeline.seams.extract.Seam {self.name}: no curve attached")
        s = np.atleast_1d(np.asarray(s_query, dtype=float))
        return self._curve.evaluate(s)

    def reoriented(self, reverse: bool = False, start_fraction: float = 0.0) -> Seam:
        """The same seam welded the other way and/or (a loop) from another start, same sampling.

        Args:
            reverse: travel the other way (x_tcp flips, and so does the push/drag of a travel angle).
            start_fraction: where the weld starts, as a fraction in [0, 1) of the length along this
                seam's own direction (loops only; an open seam starts at an end: 0, and reversed it
                starts at its other end).

        Returns:
            A seam with the same name, the same arc lengths ``s`` (so the same spacing) and the curve's
            frame rule evaluated along the new orientation; ``(False, 0.0)`` gives this seam's poses.
            A seam with corner pivots is sampled again (its pivots' ends stay waypoints).
        """
        where = f"pipeline.seams.extract.Seam.reoriented {self.name}"
        if self._curve is None or self.kind == "waypoints":
            raise ValueError(f"{where}: only a seam of a part (with its curve) can be reoriented")
        f = float(start_fraction)
        if not (0.0 <= f < 1.0) or (f != 0.0 and not self.closed):
            raise ValueError(f"{where}: start_fraction must be in [0, 1) on a loop and 0 on an open seam")
        cv = self._curve.reoriented(bool(reverse), f * self.length)
        s = cv.sample_s(cv.spacing) if cv.pivots else self.s  # pivots move: their ends are waypoints
        T, P, N = cv.evaluate(s)
        return Seam(
            self.name,
            s,
            T,
            P,
            N,
            self.closed,
            self.kind,
            self.spec_name,
            cv,
            self.solids,
            cv.pivots,
            self.source,
        )


# ----------------------------------------------------------------------------------------------
# analytic surfaces (signed distance + gradient), world frame
# ----------------------------------------------------------------------------------------------


class _Implicit:
    """Signed distance f(p) [m] and its gradient (unit outward normal) of a primitive or plane."""

    def __init__(self, kind: str, T: np.ndarray | None = None, **kw) -> None:
        self.kind = kind
        self.R = None if T is None else T[:3, :3]
        self.c = None if T is None else T[:3, 3]
        self.kw = kw

    @classmethod
    def plane(cls, point: np.ndarray, normal: np.ndarray) -> _Implicit:
        return cls("plane", None, point=np.asarray(point, float), normal=np.asarray(normal, float))

    @classmethod
    def of_solid(cls, solid: Solid) -> _Implicit | None:
        if solid.kind == "mesh":
            return None
        return cls(
            solid.kind,
            solid.T_world_solid,
            radius=solid.radius,
            length=solid.length,
            size=np.asarray(solid.size),
        )

    def moved(self, T: np.ndarray) -> _Implicit:
        """The same surface moved rigidly by T (4, 4)."""
        R, t = T[:3, :3], T[:3, 3]
        if self.kind == "plane":
            return _Implicit.plane(R @ self.kw["point"] + t, R @ self.kw["normal"])
        out = copy.copy(self)
        out.R, out.c = R @ self.R, R @ self.c + t
        return out

    def __call__(self, P: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        if self.kind == "plane":
            n = self.kw["normal"]
            return (P - self.kw["point"]) @ n, np.broadcast_to(n, P.shape).copy()
        q = (P - self.c) @ self.R  # local coordinates (K, 3)
        if self.kind == "sphere":
            rho = np.linalg.norm(q, axis=1)
            g = q / np.maximum(rho, 1e-300)[:, None]
            return rho - self.kw["radius"], g @ self.R.T
        sq = np.where(q >= 0, 1.0, -1.0)
        if self.kind == "box":
            d = np.abs(q) - self.kw["size"] / 2
            basis = np.eye(3)[None] * sq[:, None, :]  # (K, 3 comps, 3 dirs): direction of each d
            basis = np.transpose(basis, (0, 2, 1))
        else:  # cylinder: (radial, axial)
            rho = np.hypot(q[:, 0], q[:, 1])
            er = np.zeros_like(q)
            safe = rho > 1e-300
            er[safe, 0] = q[safe, 0] / rho[safe]
            er[safe, 1] = q[safe, 1] / rho[safe]
            er[~safe, 0] = 1.0
            ez = np.zeros_like(q)
            ez[:, 2] = sq[:, 2]
            d = np.stack([rho - self.kw["radius"], np.abs(q[:, 2]) - self.kw["length"] / 2], 1)
            basis = np.stack([er, ez], 1)  # (K, 2, 3)
        out = np.maximum(d, 0.0)
        out_len = np.linalg.norm(out, axis=1)
        inside = np.max(d, axis=1)
        f = out_len + np.minimum(inside, 0.0)
        w = np.where((out_len > 0)[:, None], out / np.maximum(out_len, 1e-300)[:, None], 0.0)
        k = np.argmax(d, axis=1)
        w_in = np.zeros_like(d)
        w_in[np.arange(len(d)), k] = 1.0
        w = np.where((out_len > 0)[:, None], w, w_in)
        g = np.einsum("kc,kcj->kj", w, basis)
        return f, g @ self.R.T


def _snap(P: np.ndarray, cons: list[_Implicit], iters: int = 6) -> np.ndarray:
    """Gauss-Newton projection of points (K, 3) onto the intersection of implicit surfaces."""
    if not cons or len(P) == 0:
        return P
    X = np.array(P, dtype=float)
    for _ in range(iters):
        fs, gs = zip(*(c(X) for c in cons), strict=True)
        f = np.stack(fs, 1)  # (K, m)
        J = np.stack(gs, 1)  # (K, m, 3)
        JJt = J @ np.transpose(J, (0, 2, 1)) + 1e-15 * np.eye(len(cons))
        lam = np.linalg.solve(JJt, f[..., None])[..., 0]
        X -= np.einsum("kmj,km->kj", J, lam)
        if np.max(np.abs(f)) < 1e-12:
            break
    return X


# ----------------------------------------------------------------------------------------------
# polylines
# ----------------------------------------------------------------------------------------------


@dataclass
class _Piece:
    """A polyline under construction: points (m, 3), per-surface mesh normals (m, k, 3) (NaN = analytic)."""

    P: np.ndarray
    N: np.ndarray
    closed: bool
    end_planes: tuple = (None, None)
    end_solids: tuple = (None, None)  # surface seams: the solid met at each open end (index) or None
    S: np.ndarray | None = None  # per-segment normals (m for a loop, else m - 1, k, 3), None: unknown


def _node_normals(seg_normals: np.ndarray, closed: bool) -> np.ndarray:
    """Per-node normals (m, k, 3) from per-segment ones (m or m-1, k, 3): mean of adjacent segments."""
    if closed:
        n = seg_normals + np.roll(seg_normals, 1, axis=0)
    else:
        n = np.concatenate([seg_normals[:1], seg_normals[:-1] + seg_normals[1:], seg_normals[-1:]])
    return n / np.linalg.norm(n, axis=-1, keepdims=True)


def _clip(pieces: list[_Piece], planes, base: list[_Implicit]) -> list[_Piece]:
    for p0, nrm in planes:
        out: list[_Piece] = []
        for pc in pieces:
            d = (pc.P - p0) @ nrm
            keep = d >= 0
            if keep.all():
                out.append(pc)
                continue
            if not keep.any():
                continue
            P, N, ends, S = pc.P, pc.N, pc.end_planes, pc.S
            if pc.closed:
                r = int(np.argmin(keep))  # a dropped node first
                P, N, d = (np.roll(a, -r, axis=0) for a in (P, N, d))
                P, N, d = np.vstack([P, P[:1]]), np.concatenate([N, N[:1]]), np.append(d, d[0])
                S = None if S is None else np.roll(S, -r, axis=0)  # segment k: node k -> k + 1
                ends = (None, None)
            keep = d >= 0
            idx = np.flatnonzero(keep)
            runs = np.split(idx, np.flatnonzero(np.diff(idx) > 1) + 1)
            for run in runs:
                i, j = run[0], run[-1]
                Ps, Ns = [P[i : j + 1]], [N[i : j + 1]]
                Ss = None if S is None else [S[i:j]]
                e0, e1 = (ends[0] if i == 0 else None), (ends[1] if j == len(P) - 1 else None)
                if i > 0:
                    t = d[i - 1] / (d[i - 1] - d[i])
                    x = _snap((P[i - 1] + t * (P[i] - P[i - 1]))[None], [*base, _Implicit.plane(p0, nrm)])
                    Ps.insert(0, x)
                    Ns.insert(0, (N[i - 1] + t * (N[i] - N[i - 1]))[None])
                    if Ss is not None:
                        Ss.insert(0, S[i - 1 : i])
                    e0 = (p0, nrm)
                if j < len(P) - 1:
                    t = d[j] / (d[j] - d[j + 1])
                    x = _snap((P[j] + t * (P[j + 1] - P[j]))[None], [*base, _Implicit.plane(p0, nrm)])
                    Ps.append(x)
                    Ns.append((N[j] + t * (N[j + 1] - N[j]))[None])
                    if Ss is not None:
                        Ss.append(S[j : j + 1])
                    e1 = (p0, nrm)
                Sp = None if Ss is None else np.concatenate(Ss)
                out.append(_Piece(np.vstack(Ps), np.concatenate(Ns), False, (e0, e1), S=Sp))
        pieces = out
    return pieces


def _dedupe(pc: _Piece, tol: float = 1e-7) -> _Piece:
    """Drop nodes closer than ``tol`` [m] to their predecessor (keeps the ends of open curves)."""
    P = pc.P
    step = np.linalg.norm(np.diff(P, axis=0), axis=1)
    keep = np.concatenate([[True], step > tol])
    if not pc.closed and not keep[-1]:
        keep[-1] = True
        prev = np.flatnonzero(keep[:-1])[-1]
        if prev > 0 and np.linalg.norm(P[-1] - P[prev]) <= tol:
            keep[prev] = False
    if pc.closed and np.linalg.norm(P[-1] - P[0]) <= tol and keep.sum() > 1:
        keep[np.flatnonzero(keep)[-1]] = False
    S = None
    if pc.S is not None:  # a kept node's incoming segment continues the one before the dropped nodes
        kept = np.flatnonzero(keep)
        S = pc.S[(np.roll(kept, -1) - 1) % len(P)] if pc.closed else pc.S[kept[1:] - 1]
    return _Piece(P[keep], pc.N[keep], pc.closed, pc.end_planes, pc.end_solids, S)


def _smooth_normals(P: np.ndarray, N: np.ndarray, closed: bool) -> np.ndarray:
    """Smooth unit vectors (m, 3) along the polyline: Gaussian-weighted local linear fit in arc length.

    sigma = 2 x median edge length. The local linear fit (rather than a plain average) has no bias at
    the ends of open curves or where the normal turns steadily.
    """
    step = np.linalg.norm(np.diff(np.vstack([P, P[:1]]) if closed else P, axis=0), axis=1)
    u = np.concatenate([[0.0], np.cumsum(step)])[: len(P)]
    sigma = 2.0 * float(np.median(step))
    D = u[None, :] - u[:, None]  # (i, j): u_j - u_i
    if closed:
        total = float(step.sum())
        D = (D + total / 2) % total - total / 2
    W = np.exp(-0.5 * (D / sigma) ** 2)
    S0, S1, S2 = W.sum(1), (W * D).sum(1), (W * D * D).sum(1)
    M0, M1 = W @ N, (W * D) @ N
    det = S0 * S2 - S1 * S1
    out = (S2[:, None] * M0 - S1[:, None] * M1) / np.where(det > 1e-300, det, np.inf)[:, None]
    out = np.where((det > 1e-300)[:, None], out, M0)
    return out / np.linalg.norm(out, axis=1, keepdims=True)


# ----------------------------------------------------------------------------------------------
# curves: spline + arc length + frames
# ----------------------------------------------------------------------------------------------


def _frames(P, dP, nsum, work: float, travel: float, standoff: float) -> np.ndarray:
    """TCP frames (K, 4, 4) from curve points (K, 3), travel tangents (K, 3) and normal sums (K, 3)."""
    z = -nsum / np.linalg.norm(nsum, axis=1, keepdims=True)
    x = dP - np.sum(dP * z, axis=1, keepdims=True) * z
    x /= np.linalg.norm(x, axis=1, keepdims=True)
    y = np.cross(z, x)
    R = np.stack([x, y, z], axis=-1) @ (rot_x(work) @ rot_y(travel))
    T = np.zeros((len(P), 4, 4))
    T[:, :3, :3] = R
    T[:, :3, 3] = P - standoff * R[:, :, 2]
    T[:, 3, 3] = 1.0
    return T


def _spline(u: np.ndarray, Y: np.ndarray, closed: bool):
    """Interpolating cubic spline Y(u) (periodic for loops, not-a-knot otherwise; linear if < 4 points)."""
    if len(u) < 4:
        return linear_spline(u, Y)
    return CubicSpline(u, Y, bc_type="periodic" if closed else "not-a-knot")


class _Rigid:
    """A spline of points (``t`` given) or of directions (``t`` None) moved by a rotation R (3, 3)."""

    def __init__(self, f, R: np.ndarray, t: np.ndarray | None) -> None:
        self.f, self.R, self.t = f, R, t

    def __call__(self, x, nu: int = 0) -> np.ndarray:
        y = (self.f(x, nu) if nu else self.f(x)) @ self.R.T
        return y + self.t if (self.t is not None and nu == 0) else y


class _RigidRotations:
    """A rotation interpolant (``Slerp``) premultiplied by R (3, 3)."""

    def __init__(self, f, R: np.ndarray) -> None:
        self.f, self.R = f, R

    def __call__(self, t) -> np.ndarray:
        return self.R @ self.f(t)


def _forward(a: np.ndarray, b: np.ndarray, spec: SeamSpec) -> bool:
    """Whether an open curve from ``a`` to ``b`` (3,) runs as the start/direction rules say.

    Its start is the end nearest ``spec.start``, else it runs along ``spec.direction`` (end to end),
    else it starts at the end of larger (x, y, z) (rounded to 0.1 um).
    """
    if spec.start is not None:
        return bool(np.linalg.norm(a - spec.start) <= np.linalg.norm(b - spec.start))
    if spec.direction is not None:
        return float((b - a) @ spec.direction) >= 0
    return tuple(np.round(a, 7)) >= tuple(np.round(b, 7))


def _loop_sign(P: np.ndarray) -> float:
    """+1 if the loop through P (m, 3) (last point not repeated) runs counter-clockwise, else -1.

    Counter-clockwise about the first world axis among +z, +x, +y that carries >= 10 % of the loop's
    area vector.
    """
    c = P.mean(0)
    A = 0.5 * np.sum(np.cross(P - c, np.roll(P, -1, axis=0) - c), axis=0)
    for e in (2, 0, 1):
        if abs(A[e]) >= 0.1 * np.linalg.norm(A):
            return 1.0 if A[e] > 0 else -1.0
    return 1.0


def _rule_start(P: np.ndarray, spec: SeamSpec) -> int:
    """Index of a loop's start point in P (m, 3): nearest ``spec.start``, else the largest (x, y, z)."""
    if spec.start is not None:
        return int(np.argmin(np.linalg.norm(P - spec.start, axis=1)))
    r = np.round(P, 7)
    return int(np.lexsort((r[:, 2], r[:, 1], r[:, 0]))[-1])


class _Curve:
    """Spline through snapped seam points with analytic or smoothed mesh normals, oriented."""

    def __init__(
        self,
        pc: _Piece,
        surfaces: list[_Implicit | None],
        process,
        spec: SeamSpec,
        *,
        orient: bool = True,
        inset: float = 0.0,
    ) -> None:
        """The spline of piece ``pc``, oriented by the rules unless ``orient`` is False.

        ``orient`` False keeps the piece's own start and direction (a section of a cornered seam);
        ``inset`` [m]: analytic normals are taken that far inside the ends (a section ending on a
        solid's edge, where the surface normal jumps).
        """
        P, closed = pc.P, pc.closed
        self.closed = closed
        self.inset = inset
        self.surfaces = surfaces
        self.process = process
        Pc = np.vstack([P, P[:1]]) if closed else P
        u = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(Pc, axis=0), axis=1))])
        self.spl = _spline(u, Pc, closed)
        self.nspl = []
        for j, surf in enumerate(surfaces):
            if surf is None:
                Nj = _smooth_normals(P, pc.N[:, j], closed)
                Nj = np.vstack([Nj, Nj[:1]]) if closed else Nj
                self.nspl.append(_spline(u, Nj, closed))
            else:
                self.nspl.append(None)
        # arc-length table
        ud = np.linspace(u[:-1], u[1:], _SUB + 1, axis=1)[:, :-1].ravel()
        ud = np.append(ud, u[-1])
        h = np.diff(ud)
        mid = (ud[:-1] + ud[1:]) / 2
        qp = mid[:, None] + 0.5 * h[:, None] * _GL_X[None]
        speed = np.linalg.norm(self.spl(qp.ravel(), 1), axis=1).reshape(qp.shape)
        sd = np.concatenate([[0.0], np.cumsum(0.5 * h * (speed @ _GL_W))])
        self.L = float(sd[-1])
        self.U = PchipInterpolator(sd, ud)
        self.s_dense = sd
        self.P_dense = self.spl(ud)
        if orient:
            self._orient(spec)
        else:
            self.sign, self.s0 = 1.0, 0.0

    def _orient(self, spec: SeamSpec) -> None:
        Pd, L = self.P_dense, self.L
        self.sign, self.s0 = 1.0, 0.0
        if self.closed:
            self.sign = _loop_sign(Pd[:-1])
            self.s0 = float(self.s_dense[_rule_start(Pd[:-1], spec)])
            if spec.direction is not None:
                t = self.spl(float(self.U(self.s0)), 1) * self.sign
                dot = float(t @ spec.direction)
                if abs(dot) > 1e-9 * np.linalg.norm(t):
                    self.sign *= 1.0 if dot > 0 else -1.0
        elif not _forward(Pd[0], Pd[-1], spec):
            self.sign, self.s0 = -1.0, L

    def raw(self, s: np.ndarray) -> np.ndarray:
        """Arc length in the spline's own parametrisation for seam arc lengths ``s`` (K,) [m]."""
        if self.closed:
            return np.mod(self.s0 + self.sign * s, self.L)
        if np.any(s < -1e-9) or np.any(s > self.L + 1e-9):
            raise ValueError(f"arc length outside [0, {self.L}] on an open seam")
        return np.clip(self.s0 + self.sign * s, 0.0, self.L)

    def evaluate(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        raw = self.raw(s)
        u = self.U(raw)
        P = self.spl(u)
        dP = self.spl(u, 1) * self.sign
        P_n = P if not self.inset else self.spl(self.U(np.clip(raw, self.inset, self.L - self.inset)))
        normals = []
        for surf, nspl in zip(self.surfaces, self.nspl, strict=True):
            if surf is None:
                n = nspl(u)
                normals.append(n / np.linalg.norm(n, axis=1, keepdims=True))
            else:
                normals.append(surf(P_n)[1])
        Nst = np.stack(normals, 1)  # (K, k, 3)
        pr = self.process
        T = _frames(P, dP, Nst.sum(1), pr.work_angle, pr.travel_angle, pr.standoff)
        return T, P, (Nst[:, 0] if Nst.shape[1] == 1 else Nst)

    def start_point(self) -> np.ndarray:
        return self.spl(float(self.U(self.raw(np.zeros(1))[0])))

    def sample_s(self, spacing: float) -> np.ndarray:
        """Waypoint arc lengths (n + 1,) [m]: uniform, at most ``spacing`` apart."""
        n = max(1, math.ceil(self.L / spacing - 1e-9))
        return np.linspace(0.0, self.L, n + 1)

    pivots: tuple[tuple[float, float, float], ...] = ()

    def reoriented(self, reverse: bool, start: float) -> _Curve:
        """The same curve from arc length ``start`` [m] of its current orientation, reversed if ``reverse``.

        Only the orientation changes (``sign``, ``s0``; an open curve's start stays at an end: reversed,
        it starts at the other one); spline, normals and arc-length table are shared.
        """
        cv = copy.copy(self)
        if self.closed:
            cv.s0 = float(self.raw(np.array([start]))[0])
        elif reverse:
            cv.s0 = self.L - self.s0
        cv.sign = -self.sign if reverse else self.sign
        return cv

    def moved(self, T: np.ndarray, spec: SeamSpec) -> _Curve:
        """The same curve moved rigidly by T (4, 4), re-oriented by the start/direction rules.

        The spline, its normals and surfaces move with the part (the arc-length table is unchanged);
        start and direction are chosen again on the moved curve with ``spec`` (the moved seam
        declaration), exactly as :func:`extract_seams` would on a part built at the moved pose.
        """
        R, t = T[:3, :3], T[:3, 3]
        cv = copy.copy(self)
        cv.spl = _Rigid(self.spl, R, t)
        cv.nspl = [None if n is None else _Rigid(n, R, None) for n in self.nspl]
        cv.surfaces = [None if f is None else f.moved(T) for f in self.surfaces]
        cv.P_dense = self.P_dense @ R.T + t
        cv._orient(spec)
        return cv


CORNER_TURN = math.radians(30.0)
"""A seam polyline vertex whose travel direction turns by more than this is a sharp corner: the seam
keeps it (no spline through it) and the torch pivots about it (:class:`_CornerCurve`). Above the
22.5 deg of the coarsest tessellated circle (16 segments)."""
PIVOT_STEP = math.radians(2.0)
"""Largest rotation of the torch frame between two waypoints of a corner pivot [rad]."""


def _corner_nodes(P: np.ndarray, closed: bool) -> np.ndarray:
    """Indices of the vertices of a polyline (m, 3) turning by more than :data:`CORNER_TURN`."""
    m = len(P)
    D = np.diff(np.vstack([P, P[:1]]) if closed else P, axis=0)
    if closed:
        prev, nxt, idx = np.roll(D, 1, axis=0), D, np.arange(m)
    else:
        prev, nxt, idx = D[:-1], D[1:], np.arange(1, m - 1)
    if not len(idx):
        return idx
    c = np.einsum("ij,ij->i", prev, nxt) / np.maximum(
        np.linalg.norm(prev, axis=1) * np.linalg.norm(nxt, axis=1), 1e-300
    )
    return idx[np.arccos(np.clip(c, -1.0, 1.0)) > CORNER_TURN]


def _rule_order(P: np.ndarray, closed: bool, spec: SeamSpec) -> tuple[np.ndarray, np.ndarray]:
    """Node and segment order (m,), (m or m - 1,) of a polyline after the start/direction rules.

    The rules of :meth:`_Curve._orient` applied to the polyline's nodes: a loop runs counter-clockwise
    about the first of +z, +x, +y carrying >= 10 % of its area vector (or along ``spec.direction``)
    and starts at the node nearest ``spec.start`` or at its largest (x, y, z); an open polyline starts
    at the end nearest ``spec.start``, or along ``spec.direction``, or at its end of larger (x, y, z).
    Segment k of the result joins result nodes k and k + 1.
    """
    m = len(P)
    if not closed:
        forward = _forward(P[0], P[-1], spec)
        nodes = np.arange(m) if forward else np.arange(m)[::-1]
        return nodes, (np.arange(m - 1) if forward else np.arange(m - 1)[::-1])
    sign, i = int(_loop_sign(P)), _rule_start(P, spec)
    if spec.direction is not None:
        t = P[(i + 1) % m] - P[i] if sign > 0 else P[i - 1] - P[i]
        if float(t @ spec.direction) < 0:
            sign = -sign
    nodes = (i + sign * np.arange(m)) % m
    return nodes, (nodes if sign > 0 else np.roll(nodes, -1))


@dataclass(frozen=True, eq=False)
class _Pivot:
    """A corner pivot: the TCP on ``point`` (3,) [m] while the frame turns by ``angle`` [rad].

    ``rot``: the rotation from the arriving side's frame to the leaving side's (a ``Slerp`` over
    [0, 1]); ``n_a``/``n_b``: the surface normals at either end ((k, 3) or (3,)), blended along it.
    """

    rot: Slerp
    n_a: np.ndarray
    n_b: np.ndarray
    point: np.ndarray
    angle: float


class _CornerCurve:
    """A seam with sharp corners: smooth sections (each a :class:`_Curve`) joined by corner pivots.

    The polyline is oriented by the start/direction rules (:func:`_rule_order`) and cut at every
    vertex turning by more than :data:`CORNER_TURN`. Each section has its own spline and normals (the
    faces of its side: no smoothing across a corner), so it meets the corner with its own torch frame;
    at the corner the TCP stays on the corner point while the frame turns (slerp) from the arriving
    section's frame to the leaving one's: a *pivot*, welded (the arc stays on the joint).

    The path parameter ``s`` [m] is the arc length along the sections plus, per pivot of angle theta,
    ``theta * travel_speed / pivot_speed``: the planner advances ``s`` at the travel speed, so the torch
    turns about the corner at ``process.pivot_speed`` (timing slows down where the joints need it).
    ``pivots`` lists them as (s0, s1, theta) in seam ``s``. A loop with corners starts in the middle of
    the section holding the rule's start node (a weld start away from a corner), or at the point
    nearest ``spec.start``.
    """

    def __init__(
        self,
        pc: _Piece,
        surfaces: list,
        process,
        spec: SeamSpec,
        *,
        order: tuple[np.ndarray, np.ndarray] | None = None,
        start_point: np.ndarray | None = None,
    ) -> None:
        """Sections and pivots of piece ``pc``.

        ``order``: node and segment order (default: the rules); ``start_point``: a loop starts at the
        section point nearest it (default: ``spec.start``, else the rule's).
        """
        self._args = (pc, surfaces, process, spec)
        self.process = process
        self.closed = pc.closed
        self.spacing = process.spacing  # what Seam.reoriented samples a reoriented copy with
        nodes, segs = order if order is not None else _rule_order(pc.P, pc.closed, spec)
        self._order = (nodes, segs)
        P, N = pc.P[nodes], pc.N[nodes]
        S = None if pc.S is None else pc.S[segs]
        m = len(P)
        corners = _corner_nodes(P, pc.closed)
        if self.closed:  # start the node list at the first corner; the rule's start node is then i0
            r = int(corners[0])
            P, N = np.roll(P, -r, axis=0), np.roll(N, -r, axis=0)
            S = None if S is None else np.roll(S, -r, axis=0)
            i0, corners = (m - r) % m, corners - r
            bounds = [*corners.tolist(), m]
            P, N = np.vstack([P, P[:1]]), np.concatenate([N, N[:1]])
        else:
            i0, bounds = 0, [0, *corners.tolist(), m - 1]
        self.sections: list[_Curve] = []
        for a, b in zip(bounds[:-1], bounds[1:], strict=True):
            Nk = N[a : b + 1] if S is None else _node_normals(S[a:b], False)
            sec = _Piece(P[a : b + 1], Nk, False)
            L = float(np.linalg.norm(np.diff(sec.P, axis=0), axis=1).sum())
            self.sections.append(_Curve(sec, surfaces, process, spec, orient=False, inset=min(1e-5, L / 4)))
        items: list[tuple] = []  # ("track", section, length) or ("pivot", _Pivot, length)
        rate = process.travel_speed / process.pivot_speed  # path length per radian of pivot [m/rad]
        for k, sec in enumerate(self.sections):
            items.append(("track", sec, sec.L))
            if k + 1 < len(self.sections) or self.closed:
                nxt = self.sections[(k + 1) % len(self.sections)]
                Ta, Pa, Na = sec.evaluate(np.array([sec.L]))
                Tb, _Pb, Nb = nxt.evaluate(np.zeros(1))
                theta = float(rotation_angle(Ta[:1, :3, :3], Tb[:1, :3, :3])[0])
                if theta > 1e-9:
                    rot = Slerp(np.array([0.0, 1.0]), np.stack([Ta[0, :3, :3], Tb[0, :3, :3]]))
                    items.append(("pivot", _Pivot(rot, Na[0], Nb[0], Pa[0], theta), theta * rate))
        self.items = items
        self.B = np.concatenate([[0.0], np.cumsum([it[2] for it in items])])
        self.L = float(self.B[-1])
        self.s0 = 0.0
        target = start_point if start_point is not None else spec.start
        if self.closed:
            if target is not None:
                best = min(
                    (float(np.min(np.linalg.norm(sec.P_dense - target, axis=1))), k)
                    for k, sec in enumerate(self.sections)
                )[1]
                sec = self.sections[best]
                j = int(np.argmin(np.linalg.norm(sec.P_dense - target, axis=1)))
                self.s0 = float(self.B[self._item_of_section(best)] + sec.s_dense[j])
            else:  # the middle of the section holding the rule's start node
                k = int(np.searchsorted(np.asarray(bounds), i0, side="right")) - 1
                self.s0 = float(self.B[self._item_of_section(k)] + 0.5 * self.sections[k].L)
        self.pivots = self._pivots()

    def _item_of_section(self, k: int) -> int:
        return [i for i, it in enumerate(self.items) if it[0] == "track"][k]

    def _pivots(self) -> tuple[tuple[float, float, float], ...]:
        out = []
        for i, it in enumerate(self.items):
            if it[0] == "pivot":
                a = (self.B[i] - self.s0) % self.L if self.closed else self.B[i]
                out.append((float(a), float(a + it[2]), float(it[1].angle)))
        return tuple(sorted(out))

    def raw(self, s: np.ndarray) -> np.ndarray:
        """Path parameter from the first section's start for seam ``s`` (K,) [m]."""
        if self.closed:
            return np.mod(self.s0 + s, self.L)
        if np.any(s < -1e-9) or np.any(s > self.L + 1e-9):
            raise ValueError(f"arc length outside [0, {self.L}] on an open seam")
        return np.clip(s, 0.0, self.L)

    def evaluate(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        u = self.raw(np.asarray(s, dtype=float))
        item = np.clip(np.searchsorted(self.B, u, side="right") - 1, 0, len(self.items) - 1)
        k = len(u)
        T, P = np.zeros((k, 4, 4)), np.zeros((k, 3))
        N = None
        for i in np.unique(item):
            sel = item == i
            kind, obj, length = self.items[i]
            local = np.clip(u[sel] - self.B[i], 0.0, length)
            if kind == "track":
                Ti, Pi, Ni = obj.evaluate(local)
            else:
                f = local / length
                Ti = np.zeros((sel.sum(), 4, 4))
                Ti[:, :3, :3] = obj.rot(f)
                Ti[:, :3, 3] = obj.point - self.process.standoff * Ti[:, :3, 2]
                Ti[:, 3, 3] = 1.0
                Pi = np.broadcast_to(obj.point, (sel.sum(), 3))
                w = f[(...,) + (None,) * obj.n_a.ndim]
                Ni = obj.n_a[None] * (1.0 - w) + obj.n_b[None] * w
                Ni = Ni / np.linalg.norm(Ni, axis=-1, keepdims=True)
            if N is None:
                N = np.zeros((k, *Ni.shape[1:]))
            T[sel], P[sel], N[sel] = Ti, Pi, Ni
        return T, P, N

    def start_point(self) -> np.ndarray:
        return self.evaluate(np.zeros(1))[1][0]

    def sample_s(self, spacing: float) -> np.ndarray:
        """Waypoint ``s`` (n,) [m], every section end (a corner) one of them.

        Sections are sampled at most ``spacing`` apart (+0.1 %), pivots at most :data:`PIVOT_STEP` of
        rotation.
        """
        starts = (self.B - self.s0) % self.L if self.closed else self.B
        cuts = np.unique(
            np.concatenate([[0.0, self.L], starts[(starts > 1e-12) & (starts < self.L - 1e-12)]])
        )
        out = [np.zeros(1)]
        for a, b in zip(cuts[:-1], cuts[1:], strict=True):
            u = self.raw(np.array([0.5 * (a + b)]))[0]
            i = min(int(np.searchsorted(self.B, u, side="right")) - 1, len(self.items) - 1)
            kind, obj, length = self.items[i]
            if kind == "track":
                # within 0.1 % of the spacing: CAD points sit on a 1 um grid, a 60.0000002 mm side
                # must not get one more waypoint than its 60 mm twin at another pose
                n = max(1, math.ceil((b - a) / spacing - 1e-3))
            else:
                n = max(1, math.ceil(obj.angle * (b - a) / length / PIVOT_STEP - 1e-9))
            out.append(np.linspace(a, b, n + 1)[1:])
        return np.concatenate(out)

    def reoriented(self, reverse: bool, start: float) -> _CornerCurve:
        """The same seam from path parameter ``start`` [m] of this orientation, reversed if ``reverse``.

        A loop starts at the section point nearest the point at ``start`` (a start inside a pivot:
        its corner); an open seam reversed starts at its other end.
        """
        pc, surfaces, process, spec = self._args
        nodes, segs = self._order
        m = len(nodes)
        if reverse and self.closed:
            nodes = np.r_[nodes[:1], nodes[1:][::-1]]
            forward = (nodes[1] - nodes[0]) % m == 1  # along the piece's own node numbering
            segs = nodes if forward else np.roll(nodes, -1)
        elif reverse:
            nodes, segs = nodes[::-1], segs[::-1]
        point = self.evaluate(np.array([start]))[1][0] if self.closed else None
        return _CornerCurve(pc, surfaces, process, spec, order=(nodes, segs), start_point=point)

    def moved(self, T: np.ndarray, spec: SeamSpec) -> _CornerCurve:
        """The same seam moved rigidly by T (4, 4), oriented again by the rules with ``spec``."""
        pc, surfaces, process, _spec = self._args
        R, t = T[:3, :3], T[:3, 3]
        moved = _Piece(pc.P @ R.T + t, pc.N @ R.T, pc.closed, S=None if pc.S is None else pc.S @ R.T)
        return _CornerCurve(moved, [None if f is None else f.moved(T) for f in surfaces], process, spec)


def _curve(pc: _Piece, surfaces: list, process, spec: SeamSpec) -> _Curve | _CornerCurve:
    """The seam curve of a polyline piece: one spline, or sections and pivots if it has sharp corners."""
    if len(_corner_nodes(pc.P, pc.closed)):
        return _CornerCurve(pc, surfaces, process, spec)
    return _Curve(pc, surfaces, process, spec)


class _PathCurve:
    """Paper-style path: cubic position spline + slerp orientation over a chord-length parameter."""

    def __init__(self, spec: SeamSpec) -> None:
        Ts = spec.Ts_world_waypoint
        P = Ts[:, :3, 3]
        t = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(P, axis=0), axis=1))])
        t /= t[-1]
        self.t_knots = t
        if spec.interpolate == "linear" or len(P) == 2:
            self.pos = linear_spline(t, P)
        else:
            self.pos = CubicSpline(t, P, bc_type="not-a-knot")
        self.rot = Slerp(t, Ts[:, :3, :3])
        self.samples = spec.samples
        self.key = spec.key
        n_dense = 64 * (len(P) - 1)
        td = np.linspace(0.0, 1.0, n_dense + 1)
        if spec.samples:
            td = np.union1d(td, np.linspace(0.0, 1.0, spec.samples))
        h = np.diff(td)
        qp = (td[:-1] + td[1:])[:, None] / 2 + 0.5 * h[:, None] * _GL_X[None]
        speed = np.linalg.norm(self.pos(qp.ravel(), 1), axis=1).reshape(qp.shape)
        sd = np.concatenate([[0.0], np.cumsum(0.5 * h * (speed @ _GL_W))])
        self.t_dense, self.s_dense, self.L = td, sd, float(sd[-1])
        self.T_of_s = PchipInterpolator(sd, td)

    def sample_s(self, spacing: float, source=None) -> np.ndarray:
        if self.samples:
            _check_count(source, f"{self.key}.samples", self.samples, self.L, spacing)
            idx = np.searchsorted(self.t_dense, np.linspace(0.0, 1.0, self.samples))
            return self.s_dense[idx]
        n = max(1, math.ceil(self.L / spacing - 1e-9))
        _check_count(source, "process.spacing", n + 1, self.L, spacing)
        return np.linspace(0.0, self.L, n + 1)

    def moved(self, T: np.ndarray) -> _PathCurve:
        """The same path moved rigidly by T (4, 4) (positions and orientations; same sampling)."""
        cv = copy.copy(self)
        cv.pos = _Rigid(self.pos, T[:3, :3], T[:3, 3])
        cv.rot = _RigidRotations(self.rot, T[:3, :3])
        return cv

    def evaluate(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        if np.any(s < -1e-9) or np.any(s > self.L + 1e-9):
            raise ValueError(f"arc length outside [0, {self.L}] on a waypoint path")
        t = np.clip(self.T_of_s(np.clip(s, 0.0, self.L)), 0.0, 1.0)
        P = self.pos(t)
        T = np.zeros((len(s), 4, 4))
        T[:, :3, :3] = self.rot(t)
        T[:, :3, 3] = P
        T[:, 3, 3] = 1.0
        return T, P, -T[:, :3, 2]


# ----------------------------------------------------------------------------------------------
# extraction
# ----------------------------------------------------------------------------------------------


def _edge_pairs(wp: Workpiece) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Undirected edges (E, 2) of the mesh and their two triangles (E,), (E,)."""
    he, ta, tb = paired_edges(wp.faces, len(wp.vertices), "workpiece mesh")
    return np.sort(he, axis=1), ta, tb


def _face_normals(wp: Workpiece, tris: np.ndarray) -> np.ndarray:
    v = wp.vertices[wp.faces[tris]]
    n = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
    return n / np.linalg.norm(n, axis=1, keepdims=True)


def _intersection_pieces(cell: Cell, wp: Workpiece, spec: SeamSpec) -> list[_Piece]:
    ia, ib = (wp.solid_index(n) for n in spec.solids)
    edges, t1, t2 = _edge_pairs(wp)
    s1, s2 = wp.tri_solid[t1], wp.tri_solid[t2]
    mask = ((s1 == ia) & (s2 == ib)) | ((s1 == ib) & (s2 == ia))
    if not mask.any():
        a, b = spec.solids
        raise SpecError(
            f"{cell.source}: {spec.key}.intersection: solids '{a}' and '{b}' do not intersect "
            f"(their surfaces never meet in the united workpiece) (valid: two solids that overlap)"
        )
    edges = edges[mask]
    ta = np.where(s1[mask] == ia, t1[mask], t2[mask])
    tb = np.where(s1[mask] == ia, t2[mask], t1[mask])
    seg_n = np.stack([_face_normals(wp, ta), _face_normals(wp, tb)], 1)  # (M, 2, 3)
    pieces = []
    for nodes, segs, closed in chain_segments(edges):
        P = wp.vertices[nodes]
        sn = seg_n[segs]
        pieces.append(_Piece(P, _node_normals(sn, closed), closed, S=sn))
    return pieces


def _surface_pieces(cell: Cell, wp: Workpiece, spec: SeamSpec) -> list[_Piece]:
    isolid = wp.solid_index(spec.solids[0])
    tris = np.flatnonzero(wp.tri_solid == isolid)
    F = wp.faces[tris]
    d = (wp.vertices - spec.plane_point) @ spec.plane_normal
    pos = d >= 0
    npos = pos[F].sum(1)
    cross = (npos > 0) & (npos < 3)
    if not cross.any():
        raise SpecError(
            f"{cell.source}: {spec.key}.plane: the plane does not cut the surface of solid "
            f"'{spec.solids[0]}' (valid: a plane through the solid's visible surface)"
        )
    F, tris = F[cross], tris[cross]
    # the two edges of each crossing triangle whose ends are on different sides
    e = np.stack([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]], 1)  # (T, 3, 2)
    ce = pos[e[..., 0]] != pos[e[..., 1]]  # (T, 3), exactly two True per row
    lo, hi = e.min(2), e.max(2)
    nV = len(wp.vertices) + 1
    ekey = lo * nV + hi
    pair = ekey[ce].reshape(-1, 2)
    uniq, inv = np.unique(pair.ravel(), return_inverse=True)
    seg = inv.reshape(-1, 2)
    a, b = uniq // nV, uniq % nV
    t = d[a] / (d[a] - d[b])
    X = wp.vertices[a] + t[:, None] * (wp.vertices[b] - wp.vertices[a])
    seg_n = _face_normals(wp, tris)[:, None, :]  # (M, 1, 3)
    # which solid a curve meets where it leaves this solid's surface (the other triangle of that edge)
    edges, t1, t2 = _edge_pairs(wp)
    all_keys = edges[:, 0] * nV + edges[:, 1]
    order = np.argsort(all_keys)

    def other_solid(node: int) -> int | None:
        j = order[np.searchsorted(all_keys, uniq[node], sorter=order)]
        k = [int(wp.tri_solid[t]) for t in (t1[j], t2[j]) if wp.tri_solid[t] != isolid]
        return k[0] if k and k[0] >= 0 else None

    pieces = []
    for nodes, segs, closed in chain_segments(seg):
        pc = _Piece(X[nodes], _node_normals(seg_n[segs], closed), closed, S=seg_n[segs])
        if not closed:
            pc.end_solids = (other_solid(nodes[0]), other_solid(nodes[-1]))
        pieces.append(pc)
    return pieces


def _geometric_seams(cell: Cell, wp: Workpiece, spec: SeamSpec) -> list[Seam]:
    solids = [cell.solid(n) for n in spec.solids]
    surfaces = [_Implicit.of_solid(s) for s in solids]
    if spec.kind == "intersection":
        pieces = _intersection_pieces(cell, wp, spec)
        base = [s for s in surfaces if s is not None]
    else:
        pieces = _surface_pieces(cell, wp, spec)
        plane = _Implicit.plane(spec.plane_point, spec.plane_normal)
        base = [s for s in surfaces if s is not None] + [plane]
    for pc in pieces:
        pc.P = _snap(pc.P, base)
        for end, k in zip((0, -1), pc.end_solids, strict=True):  # surface curve ends on another solid
            other = None if k is None else _Implicit.of_solid(cell.solids[k])
            if other is not None:
                pc.P[end] = _snap(pc.P[end][None], [*base, other])[0]
    pieces = _clip(pieces, spec.clip, base) if spec.clip else pieces
    pieces = [_dedupe(pc) for pc in pieces]
    spacing = cell.process.spacing
    curves = []
    for pc in pieces:
        if len(pc.P) < (3 if pc.closed else 2):
            continue
        cv = _curve(pc, surfaces, cell.process, spec)
        if cv.L >= spacing or len(pieces) == 1:
            curves.append(cv)
    if not curves:
        raise SpecError(
            f"{cell.source}: {spec.key}: no seam left (all pieces shorter than process.spacing "
            f"or clipped away)"
        )
    return _seams_of_curves(cell, spec, curves)


def _seams_of_curves(
    cell: Cell,
    spec: SeamSpec,
    curves: list,
    solids: list[tuple[str, ...]] | None = None,
    sources: list[str] | None = None,
) -> list[Seam]:
    """Order the oriented curves of one spec seam by their start points, name and sample them.

    ``solids``: per curve, the solids it joins (``auto`` seams; their pieces are ``intersection``
    seams); ``sources``: per curve, its detection source (``auto`` seams; else the seam kind).
    """
    spacing = cell.process.spacing
    joins = solids if solids is not None else [()] * len(curves)
    order = sorted(range(len(curves)), key=lambda i: tuple(-np.round(curves[i].start_point(), 7)))
    kind = "intersection" if spec.kind == "auto" else spec.kind
    seams = []
    for k, i in enumerate(order):
        cv = curves[i]
        _check_count(cell.source, "process.spacing", math.ceil(cv.L / spacing - 1e-9) + 1, cv.L, spacing)
        s = cv.sample_s(spacing)
        T, P, N = cv.evaluate(s)
        name = spec.name if len(order) == 1 else f"{spec.name}#{k + 1}"
        source = sources[i] if sources is not None else kind
        seams.append(Seam(name, s, T, P, N, cv.closed, kind, spec.name, cv, joins[i], cv.pivots, source))
    return seams


def _auto_seams(cell: Cell, spec: SeamSpec) -> list[Seam]:
    """The weld joints found automatically (``auto:``); sharp corners inside a joint become pivots."""
    opts = spec.auto
    assert opts is not None
    found = detect_joints(
        solid_bodies(cell.solids, cell.source),
        min_length=opts.min_length,
        corner_angle=opts.corner_angle,
        sources=opts.sources or SOURCES,
        between=tuple(spec.solids) if spec.solids else None,
        kinds=opts.kinds,
    )
    where = f"{cell.source}: {spec.key}.auto"
    if not found:
        raise SpecError(
            f"{where}: no weld joint found (valid: bodies that touch or overlap at an inside corner; "
            "`seamplan seams` lists what is found)"
        )
    curves, joins, sources = [], [], []
    for d in found:
        S = np.stack([d.segment_normals_a, d.segment_normals_b], 1) if len(d.segment_normals_a) else None
        pc = _Piece(np.array(d.points), np.stack([d.normals_a, d.normals_b], 1), bool(d.closed), S=S)
        for piece in _clip([pc], spec.clip, []) if spec.clip else [pc]:
            piece = _dedupe(piece)
            if len(piece.P) < (3 if piece.closed else 2):
                continue
            cv = _curve(piece, [None, None], cell.process, spec)
            if cv.L >= cell.process.spacing:
                curves.append(cv)
                joins.append(tuple(d.bodies) if d.bodies[0] != d.bodies[1] else (d.bodies[0],))
                sources.append(d.source)
    if not curves:
        raise SpecError(f"{where}: no seam left (all pieces shorter than process.spacing or clipped away)")
    return _seams_of_curves(cell, spec, curves, joins, sources)


MAX_WAYPOINTS = 100_000
"""Most waypoints one seam may have: planning keeps ~60 kB per waypoint (hundreds of IK candidates)."""
BYTES_PER_WAYPOINT = 60e3


def _check_count(source, key: str, n: int, length: float, spacing: float) -> None:
    """Refuse a seam sampling that would exhaust memory, before anything is allocated."""
    if n <= MAX_WAYPOINTS:
        return
    need = n * BYTES_PER_WAYPOINT / 1e9
    raise SpecError(
        f"{source}: {key}: {n:,} waypoints on a {length * 1000:.1f} mm seam would need about {need:,.0f} GB "
        f"to plan (limit {MAX_WAYPOINTS:,} per seam; valid: process.spacing >= "
        f"{length / MAX_WAYPOINTS * 1000:.4f} mm, samples <= {MAX_WAYPOINTS:,})"
    )


def extract_seams(cell: Cell, workpiece: Workpiece) -> list[Seam]:
    """All seams of a cell, in spec order (pieces of one spec seam consecutive).

    Args:
        cell: the validated cell (SI).
        workpiece: ``build_workpiece(cell)``.

    Returns:
        One :class:`Seam` per curve piece.

    Raises:
        SpecError: two solids that do not intersect, a plane that misses its solid, degenerate frames.
    """
    out: list[Seam] = []
    for spec in cell.seams:
        if spec.kind == "auto":
            out.extend(_auto_seams(cell, spec))
        elif spec.kind == "waypoints":
            cv = _PathCurve(spec)
            s = cv.sample_s(cell.process.spacing, cell.source)
            T, P, N = cv.evaluate(s)
            out.append(Seam(spec.name, s, T, P, N, False, "waypoints", spec.name, cv, source="waypoints"))
        else:
            seams = _geometric_seams(cell, workpiece, spec)
            for sm in seams:
                if not np.all(np.isfinite(sm.T_world_tcp)):
                    raise SpecError(
                        f"{cell.source}: {spec.key}: degenerate torch frame on '{sm.name}' (opposite "
                        f"normals or tangent along the torch axis) (valid: surfaces meeting at an angle)"
                    )
            out.extend(seams)
    return out


def move_seams(
    seams: list[Seam], cell: Cell, T: np.ndarray, *, fixed: frozenset[str] = frozenset()
) -> list[Seam]:
    """The seams of a part moved rigidly by T (4, 4) [m] (world frame: ``T_world_new = T @ T_world_old``).

    No mesh is rebuilt and no seam extracted again: every seam's curve (spline, normals, analytic
    surfaces) moves with the part and is re-oriented and re-ordered by the rules of
    :func:`extract_seams`, so the result is what extracting the seams of a part built at the moved pose
    gives (up to rounding): a loop's start (its point of largest x) and direction, and the order and
    ``#k`` names of the pieces, follow the world axes, not the part.

    Args:
        seams: ``extract_seams(cell_old, ...)``, in their order.
        cell: the moved cell (its seam declarations moved by T: start, direction, clip and plane
            points in the new world; used for the orientation rules and the sampling).
        T: the rigid move (4, 4) [m].
        fixed: spec names of seams that do not move with the part (waypoint paths in the world frame).

    Returns:
        The moved seams, in the order :func:`extract_seams` gives for ``cell``.
    """
    T = np.asarray(T, dtype=float)
    by_spec: dict[str, list[Seam]] = defaultdict(list)
    for sm in seams:
        by_spec[sm.spec_name or sm.name].append(sm)
    out: list[Seam] = []
    for spec in cell.seams:
        group = by_spec.get(spec.name, [])
        if spec.name in fixed or not group:
            out.extend(group)
            continue
        if spec.kind == "waypoints":
            for sm in group:
                cv = sm._curve.moved(T)
                Tm, P, N = cv.evaluate(sm.s)
                out.append(
                    Seam(sm.name, sm.s, Tm, P, N, False, "waypoints", sm.spec_name, cv, source="waypoints")
                )
            continue
        curves = [sm._curve.moved(T, spec) for sm in group]
        out.extend(
            _seams_of_curves(cell, spec, curves, [sm.solids for sm in group], [sm.source for sm in group])
        )
    return out


__all__ = ["Seam", "extract_seams", "move_seams"]
