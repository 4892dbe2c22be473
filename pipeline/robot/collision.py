"""Collision world: robot links + tool + environment as ONE pinocchio ``GeometryModel`` (coal shapes).

What counts as a collision
--------------------------
A configuration q (6,) [rad] *collides* when, after forward kinematics, any checked pair of
primitives is closer than its clearance (coal ``security_margin``; touching counts):

* **self pairs** (robot link vs robot link, tool vs robot link): every pair of links of
  ``robot.yaml`` minus its ``disabled_collision_pairs`` (adjacent links and pairs that provably never
  meet), plus every tool primitive vs every link except the last (``wrist_3_link`` on a UR arm: the
  tool is bolted to it).
  Clearance ``self_margin`` [m] (default 0: the primitives are already a few mm generous).
* **environment pairs** (robot or tool vs environment shape ``k``): every moving robot primitive and
  every tool primitive against every :class:`~pipeline.geometry.shapes.Shape`. Clearance ``margin`` [m]:
  closer than ``margin`` counts as a collision (a larger margin never frees a configuration).
  Environment shapes are never checked against each other.
* the fixed ``base_link`` is not part of the per-configuration check: its contacts with the
  environment (normally the floor it stands on) do not depend on q and are listed once in
  :attr:`CollisionWorld.static_contacts`.
* the tool model ends short of the TCP on purpose (see ``robots/tools/torch22.yaml``): a torch
  whose TCP (the wire tip) is on the weld pool is not in collision with the part it welds.
* **air** checks (``check(Q, air=True)``, ``is_free(q, air=True)``) add the tool's ``tip`` primitives
  (:attr:`~pipeline.robot.description.Tool.tip`: a torch's nozzle end and wire stick-out, the part
  that touches the work while welding) against every environment shape (clearance ``margin``) and
  every robot link except the last (clearance ``self_margin``), on top of every pair above.
  They are for configurations off the seam (transfers, approach, return, the end of a lift-off):
  welding configurations, the candidates, are checked without the tip. The air pairs live in a
  second geometry model sharing the same coal shapes (no mesh is built twice), so the plain check
  costs exactly what it did; a tool without a tip has identical plain and air checks.

Environment shapes: ``halfspace`` -> ``coal.Halfspace`` (solid below the local xy plane), ``box``,
``sphere``, ``cylinder``, ``capsule`` -> coal primitives, ``mesh`` -> ``coal.BVHModelOBBRSS`` (the
triangle *surface*: a robot primitive entirely inside a closed mesh without touching a triangle is not
detected; the planner never starts inside the part).

Speed: pairs are evaluated cheap-first (halfspaces, self pairs, environment primitives, meshes; tool
and wrist first inside each group) and :meth:`CollisionWorld.check` stops at the first collision.
Pairs that cannot collide for any q are dropped at construction by a conservative reach bound
(every moving primitive stays inside a ball around the shoulder whose radius follows from the
link lengths). In front of coal, :meth:`CollisionWorld.classify` and batch :meth:`CollisionWorld.check`
(plain, not air) let a vectorised broadphase (:mod:`pipeline.robot.broadphase`: conservative distance
bounds of the primitives as capsules) decide every configuration it can, with the same codes; only the
undecided ones reach coal (``broadphase=False``: coal only). Measured numbers:
``benchmarks/bench_collision.py``, ``benchmarks/bench_candidates.py``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import coal
import numpy as np
import pinocchio as pin

from pipeline.errors import SpecError
from pipeline.geometry.shapes import Shape
from pipeline.robot.broadphase import UNDECIDED, Broadphase, Unsupported
from pipeline.robot.description import LinkShape, Tool, robot_pairs
from pipeline.robot.model import Robot

FREE = 0
"""``classify`` code of a collision-free configuration."""
SELF = 1
"""``classify`` code of a self-collision (robot-robot or tool-robot)."""
ENV0 = 2
"""``classify`` code ``ENV0 + k``: collides with environment shape ``k`` (``world.env_names[k]``)."""


def _placed(gm: Any, gd: Any, gid: int) -> tuple[Any, Any]:
    """Geometry ``gid`` of a pinocchio GeometryModel and its placement in ``gd``, as coal arguments."""
    M = gd.oMg[gid]
    return gm.geometryObjects[gid].geometry, coal.Transform3s(M.rotation, M.translation)


def _link_geometry(s: LinkShape) -> tuple[Any, float]:
    """Coal geometry of a link primitive and its bounding radius about its own frame origin [m]."""
    if s.kind == "capsule":
        return coal.Capsule(s.radius, s.length), 0.5 * s.length + s.radius
    if s.kind == "cylinder":
        return coal.Cylinder(s.radius, s.length), float(np.hypot(0.5 * s.length, s.radius))
    return coal.Sphere(s.radius), s.radius


def _env_geometry(sh: Shape) -> tuple[Any, np.ndarray, float]:
    """Coal geometry, bounding-sphere centre in the shape frame (3,) and radius [m] (inf: halfspace)."""
    if sh.kind == "halfspace":
        return coal.Halfspace(np.array([0.0, 0.0, 1.0]), 0.0), np.zeros(3), np.inf
    if sh.kind == "box":
        size = np.asarray(sh.size, dtype=float)
        if size.shape != (3,) or (size <= 0).any():
            raise SpecError(
                f"environment shape '{sh.name}': box size must be 3 positive extents [m], got {sh.size}"
            )
        return coal.Box(*size), np.zeros(3), float(np.linalg.norm(size) / 2)
    if sh.radius <= 0 and sh.kind in ("sphere", "cylinder", "capsule"):
        raise SpecError(f"environment shape '{sh.name}': {sh.kind} radius must be > 0 [m], got {sh.radius}")
    if sh.kind == "sphere":
        return coal.Sphere(sh.radius), np.zeros(3), sh.radius
    if sh.kind in ("cylinder", "capsule"):
        if sh.length <= 0:
            raise SpecError(
                f"environment shape '{sh.name}': {sh.kind} length must be > 0 [m], got {sh.length}"
            )
        if sh.kind == "cylinder":
            return coal.Cylinder(sh.radius, sh.length), np.zeros(3), float(np.hypot(sh.length / 2, sh.radius))
        return coal.Capsule(sh.radius, sh.length), np.zeros(3), sh.length / 2 + sh.radius
    if sh.kind == "mesh":
        v = np.ascontiguousarray(sh.vertices, dtype=float)
        f = np.ascontiguousarray(sh.faces, dtype=np.int64)
        if len(f) == 0 or len(v) == 0:
            raise SpecError(f"environment shape '{sh.name}': mesh has no triangles")
        if f.min() < 0 or f.max() >= len(v):
            raise SpecError(f"environment shape '{sh.name}': mesh face index out of range 0..{len(v) - 1}")
        m = coal.BVHModelOBBRSS()
        m.beginModel(len(f), len(v))
        m.addVertices(v)
        m.addTriangles(f)
        m.endModel()
        c = 0.5 * (v.min(axis=0) + v.max(axis=0))
        return m, c, float(np.linalg.norm(v - c, axis=1).max())
    raise SpecError(
        f"environment shape '{sh.name}': unknown kind {sh.kind!r}; valid: halfspace, box, sphere, "
        "cylinder, capsule, mesh"
    )


def environment_geometry(sh: Shape) -> Any:
    """The coal geometry of an environment shape, in the shape's own frame (as the world checks it).

    Raises:
        SpecError: a malformed shape (one line naming it).
    """
    return _env_geometry(sh)[0]


def tip_geometry(s: LinkShape) -> Any:
    """The coal geometry of a tool primitive (e.g. a tip shape), in its own frame (``s.T_link_shape``)."""
    return _link_geometry(s)[0]


class CollisionWorld:
    """Robot + tool + environment collision checker (see the module docstring for the rules).

    Not thread-safe (one pinocchio ``Data``/``GeometryData`` scratch per world); pickles by
    rebuilding from its constructor arguments (use one world per process).

    Attributes:
        robot: the robot.
        tool: the tool.
        margin: clearance to environment shapes [m].
        self_margin: clearance between robot/tool primitives of checked self pairs [m].
        env_names: names of the environment shapes, index ``k`` as in ``classify`` code ``2 + k``.
        geometry_names: names of all geometry objects (``<link>/<shape>``, ``tool/<shape>``, env names).
        static_contacts: environment shapes touching the fixed base (within ``margin``), not part of
            the per-configuration check.
    """

    def __init__(
        self,
        robot: Robot,
        tool: Tool,
        shapes: Sequence[Shape],
        margin: float = 0.0,
        *,
        self_margin: float = 0.0,
        broadphase: bool = True,
    ) -> None:
        """Build the geometry model and the ordered pair list.

        Args:
            robot: loaded robot (its link primitives come from ``robot.yaml``).
            tool: loaded tool (primitives in ``tool0``).
            shapes: environment shapes in the world (= ``base_link``) frame.
            margin: clearance to the environment [m], >= 0.
            self_margin: clearance for self pairs [m], >= 0.
            broadphase: decide what cheap vectorised distance bounds can decide before coal
                (:mod:`pipeline.robot.broadphase`; the same codes; False: coal only, e.g. for oracles).

        Raises:
            SpecError: negative margins, duplicate or malformed environment shapes.
        """
        for nm, v in (("margin", margin), ("self_margin", self_margin)):
            if not np.isfinite(v) or v < 0:
                raise SpecError(
                    f"pipeline.robot.collision.CollisionWorld: '{nm}' must be a finite clearance >= 0 "
                    f"[m], got {v}"
                )
        shapes = tuple(shapes)
        names = [s.name for s in shapes]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise SpecError(
                f"pipeline.robot.collision.CollisionWorld: duplicate environment shape name(s) {dup}; "
                "names must be unique"
            )
        self.robot = robot
        self.tool = tool
        self.shapes = shapes
        self.margin = float(margin)
        self.self_margin = float(self_margin)
        self.env_names: tuple[str, ...] = tuple(names)

        model = robot.model
        self._model = model
        self._data = model.createData()
        gm = pin.GeometryModel()
        self._gm = gm

        # ---- robot + tool primitives --------------------------------------------------------
        # reach bound: every point of a primitive on joint j stays within R of the shoulder point S
        jp = model.jointPlacements
        S = np.array(jp[1].translation)  # the joint-1 origin: (0, 0, d1) on a UR arm
        chain = np.zeros(model.njoints)  # bound on |origin(joint j) - S|
        # joint 2 sits at jp[1] Rz(q1) jp[2].t, within |jp[2].t| of S
        chain[2] = np.linalg.norm(jp[1].translation - S) + np.linalg.norm(jp[2].translation)
        for j in range(3, model.njoints):
            chain[j] = chain[j - 1] + np.linalg.norm(jp[j].translation)
        moving: list[tuple[int, str, float]] = []  # (geom id, link, reach radius)
        base_ids: list[int] = []
        prims = [*robot.shapes, *tool.shapes]
        for s in prims:
            fid = robot.frame_id(s.link)
            fr = model.frames[fid]
            placement = fr.placement * pin.SE3(s.T_link_shape)
            geom, rad = _link_geometry(s)
            gname = f"tool/{s.name}" if s in tool.shapes else s.full_name
            gid = gm.addGeometryObject(pin.GeometryObject(gname, fr.parentJoint, fid, placement, geom))
            if fr.parentJoint == 0:
                base_ids.append(gid)
            else:
                link = "tool0" if s in tool.shapes else s.link
                moving.append(
                    (gid, link, chain[fr.parentJoint] + np.linalg.norm(placement.translation) + rad)
                )
        link_of = {gid: link for gid, link, _ in moving}
        shapes_of_link: dict[str, list[int]] = {}
        for gid, link, _ in moving:
            shapes_of_link.setdefault(link, []).append(gid)
        shapes_of_link.setdefault("base_link", []).extend(base_ids)

        # ---- environment ------------------------------------------------------------------------
        env_ids: list[int] = []
        env_bound: list[tuple[np.ndarray, float, str]] = []
        for sh in shapes:
            geom, c_loc, rad = _env_geometry(sh)
            T = np.asarray(sh.T_world_shape, dtype=float)
            gid = gm.addGeometryObject(pin.GeometryObject(sh.name, 0, 0, pin.SE3(T), geom))
            env_ids.append(gid)
            env_bound.append((T[:3, :3] @ c_loc + T[:3, 3], rad, sh.kind))
            if sh.kind == "halfspace":
                env_bound[-1] = (T[:3, 2], float(T[:3, 2] @ T[:3, 3]), "halfspace")  # normal n, n.x0

        def lower_bound_dist(k: int) -> float:
            c, r, kind = env_bound[k]
            if kind == "halfspace":
                return max(0.0, float(c @ S) - r)  # height of S above the plane
            return max(0.0, float(np.linalg.norm(S - c)) - r)

        # ---- pairs, cheap first -------------------------------------------------------------------
        link_order = ("tool0", *reversed(robot.link_names))  # tool and wrist first
        flange = robot.flange_link
        rank = {ln: i for i, ln in enumerate(link_order)}
        self_pairs: list[tuple[int, int]] = []
        link_pairs = robot_pairs(robot)
        link_pairs += [("tool0", ln) for ln in link_order[2:] if ln in shapes_of_link and ln != flange]
        for a, b in sorted(link_pairs, key=lambda p: min(rank[p[0]], rank[p[1]])):
            for ga in shapes_of_link.get(a, []):
                for gb in shapes_of_link.get(b, []):
                    self_pairs.append((ga, gb))
        # a tool primitive on the joint-6 axis only turns about its own axis relative to the link before
        # the flange link: its distance to that link is the same for every q, so the pair is dropped;
        # touching there means the tool is mounted against it (an industrial arm's A5 housing behind
        # the flange), listed in `mounted_contacts`
        # the placements at q = 0: for the q-independent checks (this one, the static contacts below)
        gd0 = pin.GeometryData(gm)
        pin.updateGeometryPlacements(model, self._data, gm, gd0, np.zeros(model.nq))
        mounted = self._constant_tool_pairs(robot, tool, gm, gd0, link_order, shapes_of_link)
        self_pairs = [p for p in self_pairs if p not in mounted]
        self.mounted_contacts: tuple[tuple[str, str], ...] = tuple(
            (gm.geometryObjects[a].name, gm.geometryObjects[b].name) for (a, b), hit in mounted.items() if hit
        )
        """Tool/link primitive pairs in contact at every configuration (the tool's mount), never checked."""
        # the fixed base and, against horizontal planes, the shoulder (it only spins about base z) are
        # q-independent: checked once here, at q = 0, and reported as static contacts
        req = coal.CollisionRequest()
        req.security_margin = self.margin

        def touches(ga: int, gb: int) -> bool:
            return bool(
                coal.collide(*_placed(gm, gd0, ga), *_placed(gm, gd0, gb), req, coal.CollisionResult())
            )

        # joint 1 turns about the world z axis (every bundled arm; not necessarily a numeric one's URDF)
        j1_vertical = abs((robot.T_world_base @ robot.joint_origins[0])[2, 2]) > 1.0 - 1e-12
        static: list[str] = []
        env_groups: dict[str, list[tuple[int, int, int]]] = {"halfspace": [], "prim": [], "mesh": []}
        n_culled = 0
        for k, ge in enumerate(env_ids):
            sh = shapes[k]
            kind = sh.kind
            grp = "halfspace" if kind == "halfspace" else "mesh" if kind == "mesh" else "prim"
            lb = lower_bound_dist(k)
            hits = [gb for gb in base_ids if touches(gb, ge)]
            for gid, _link, reach in moving:
                if lb > reach + self.margin + 1e-9:
                    n_culled += 1
                    continue
                spin_only = gm.geometryObjects[gid].parentJoint == 1 and j1_vertical
                if kind == "halfspace" and spin_only and abs(sh.T_world_shape[2, 2]) > 1.0 - 1e-12:
                    n_culled += 1
                    if touches(gid, ge):
                        hits.append(gid)
                    continue
                env_groups[grp].append((gid, ge, k))
            if hits:
                static.append(sh.name)
        for grp in env_groups.values():
            grp.sort(key=lambda t: (rank[link_of[t[0]]], t[2]))
        ordered = (
            [(a, b, ENV0 + k) for a, b, k in env_groups["halfspace"]]
            + [(a, b, SELF) for a, b in self_pairs]
            + [(a, b, ENV0 + k) for a, b, k in env_groups["prim"]]
            + [(a, b, ENV0 + k) for a, b, k in env_groups["mesh"]]
        )
        for a, b, _ in ordered:
            gm.addCollisionPair(pin.CollisionPair(a, b))
        self._pair_code = np.array([c for _, _, c in ordered], dtype=np.int64)
        self.n_culled_pairs = n_culled
        self._gd = pin.GeometryData(gm)
        for i, code in enumerate(self._pair_code):
            self._gd.collisionRequests[i].security_margin = self.self_margin if code == SELF else self.margin
        self.geometry_names: tuple[str, ...] = tuple(g.name for g in gm.geometryObjects)
        # broadphase (AABB pre-check of all objects, inflated by the margins) for check()/is_free();
        # the naive O(n^2) manager beats the tree managers at ~15 objects (measured)
        self._bp = pin.BroadPhaseManager_NaiveCollisionManager(model, gm, self._gd)
        # classify(): one GeometryData per reason (same pair order), only that reason's pairs active;
        # scanning collision results from Python costs ~1.5 us per pair, a group call ~2-3 us
        self._groups: list[tuple[int, Any]] = []
        for code in dict.fromkeys(self._pair_code.tolist()):  # unique codes in evaluation order
            gdg = pin.GeometryData(gm)
            for i, c in enumerate(self._pair_code):
                gdg.collisionRequests[i].security_margin = self._gd.collisionRequests[i].security_margin
                if c != code:
                    gdg.deactivateCollisionPair(i)
            self._groups.append((int(code), gdg))
        self.static_contacts: tuple[str, ...] = tuple(static)

        # ---- vectorised broadphase in front of classify()/check() (same answers, see its module) ----
        n_prims = len(prims)
        self.broadphase: Broadphase | None = None
        """The conservative vectorised bounds (None: disabled, or unsupported for this robot model)."""
        if broadphase:
            bp_pairs = [(a, b if c == SELF else b - n_prims, c) for (a, b, c) in ordered]
            try:
                self.broadphase = Broadphase(robot, prims, shapes, bp_pairs, self.margin, self.self_margin)
            except Unsupported:
                self.broadphase = None

        # ---- air: the same objects and pairs plus the tool's tip (its own model, shared shapes) -----
        self._gm_air, self._gd_air, self._bp_air = gm, self._gd, self._bp
        self._air_pair_code = self._pair_code
        if tool.tip:
            gma = pin.GeometryModel()
            for go in gm.geometryObjects:  # same ids; the coal geometries are shared, not rebuilt
                gma.addGeometryObject(go)
            fid = robot.frame_id("tool0")
            fr = model.frames[fid]
            tip_ids: list[tuple[int, float]] = []
            for s in tool.tip:
                placement = fr.placement * pin.SE3(s.T_link_shape)
                geom, rad = _link_geometry(s)
                gid = gma.addGeometryObject(
                    pin.GeometryObject(f"tip/{s.name}", fr.parentJoint, fid, placement, geom)
                )
                tip_ids.append((gid, chain[fr.parentJoint] + np.linalg.norm(placement.translation) + rad))
            extra: dict[str, list] = {g: [] for g in ("halfspace", "prim", "mesh", "self")}
            for k, ge in enumerate(env_ids):
                kind = shapes[k].kind
                grp = "halfspace" if kind == "halfspace" else "mesh" if kind == "mesh" else "prim"
                for gid, reach in tip_ids:
                    if lower_bound_dist(k) > reach + self.margin + 1e-9:
                        continue
                    extra[grp].append((gid, ge, ENV0 + k))
            for ln in link_order[2:]:
                if ln != flange:
                    for gb in shapes_of_link.get(ln, []):
                        extra["self"].extend((gid, gb, SELF) for gid, _ in tip_ids)
            ordered_air = extra["halfspace"] + extra["prim"] + ordered + extra["mesh"] + extra["self"]
            for a, b, _ in ordered_air:
                gma.addCollisionPair(pin.CollisionPair(a, b))
            self._air_pair_code = np.array([c for _, _, c in ordered_air], dtype=np.int64)
            gda = pin.GeometryData(gma)
            for i, code in enumerate(self._air_pair_code):
                gda.collisionRequests[i].security_margin = self.self_margin if code == SELF else self.margin
            self._gm_air, self._gd_air = gma, gda
            self._bp_air = pin.BroadPhaseManager_NaiveCollisionManager(model, gma, gda)
        self.tip_names: tuple[str, ...] = tuple(f"tip/{s.name}" for s in tool.tip)
        """Geometry names of the tool's tip primitives (checked by the air checks only)."""

    def _constant_tool_pairs(self, robot, tool, gm, gd0, link_order, shapes_of_link) -> dict:
        """Pairs (tool geometry, geometry of the link before the flange link) whose distance is constant.

        Returns ``{(ga, gb): touching}`` for tool primitives whose segment lies on the joint-6 axis
        (their relative motion is a rotation about their own axis), ``touching`` at ``self_margin``,
        measured at the placements ``gd0`` (any q gives the same).
        """
        out: dict[tuple[int, int], bool] = {}
        before = link_order[2] if len(link_order) > 2 else None
        if before is None or before not in shapes_of_link:
            return out
        tail_inv = np.linalg.inv(robot.T_chain_tool0)  # joint-6 frame in tool0: the axis is its z
        c, d = tail_inv[:3, 3], tail_inv[:3, 2]

        def on_axis(p: np.ndarray) -> bool:
            r = p - c
            return bool(np.linalg.norm(r - (r @ d) * d) < 1e-9)

        req = coal.DistanceRequest()
        for s in tool.shapes:
            if not (on_axis(s.p0) and on_axis(s.p1)):
                continue
            ga = gm.getGeometryId(f"tool/{s.name}")
            for gb in shapes_of_link[before]:
                dist = coal.distance(*_placed(gm, gd0, ga), *_placed(gm, gd0, gb), req, coal.DistanceResult())
                out[(ga, gb)] = bool(dist <= self.self_margin)
        return out

    def __reduce__(self):
        args = (
            self.robot,
            self.tool,
            self.shapes,
            self.margin,
            self.self_margin,
            self.broadphase is not None,
        )
        return (_rebuild, args)

    @property
    def n_pairs(self) -> int:
        """Number of checked geometry pairs."""
        return len(self._pair_code)

    @property
    def pair_names(self) -> list[tuple[str, str]]:
        """Names of the checked pairs, in evaluation order."""
        go = self._gm.geometryObjects
        return [(go[p.first].name, go[p.second].name) for p in self._gm.collisionPairs]

    @property
    def air_pair_names(self) -> list[tuple[str, str]]:
        """Names of the pairs of the air checks (every plain pair plus the tip's), in evaluation order."""
        go = self._gm_air.geometryObjects
        return [(go[p.first].name, go[p.second].name) for p in self._gm_air.collisionPairs]

    def _Q(self, Q: Any) -> np.ndarray:
        Qa = np.ascontiguousarray(Q, dtype=float)
        if Qa.ndim == 1:
            Qa = Qa[None]
        if Qa.ndim != 2 or Qa.shape[1] != 6:
            raise ValueError(
                "pipeline.robot.collision.CollisionWorld: configurations must have shape (M, 6), got "
                f"{np.shape(Q)}"
            )
        return Qa

    def check(self, Q: Any, *, air: bool = False) -> np.ndarray:
        """True where a configuration COLLIDES.

        Args:
            Q: joint configurations (M, 6) [rad].
            air: also check the tool's tip (a configuration off the seam; see the module docstring).

        Returns:
            bool (M,).
        """
        Qa = self._Q(Q)
        m, d, bp = self._model, self._data, self._bp_air if air else self._bp
        out = np.empty(Qa.shape[0], dtype=bool)
        todo: Any = range(Qa.shape[0])
        if self.broadphase is not None and not air and Qa.shape[0] > 1:
            code = self.broadphase.classify(Qa)
            out[:] = code != FREE
            todo = np.flatnonzero(code == UNDECIDED).tolist()
        cc = pin.computeCollisions
        for i in todo:  # pinocchio has no batch API; one C++ call per configuration
            out[i] = cc(m, d, bp, Qa[i], True)
        return out

    def is_free(self, q: Any, *, air: bool = False) -> bool:
        """True (a Python ``bool``) if configuration q (6,) [rad] is collision-free (``air``: tip too)."""
        qa = np.ascontiguousarray(q, dtype=float)
        if qa.shape != (6,):
            raise ValueError(
                f"pipeline.robot.collision.CollisionWorld.is_free: q must have shape (6,), got {qa.shape}"
            )
        bp = self._bp_air if air else self._bp
        return not bool(pin.computeCollisions(self._model, self._data, bp, qa, True))

    def is_free_air(self, q: Any) -> bool:
        """``is_free(q, air=True)``: collision-free with the tool's tip (a validity callable for bridges)."""
        return self.is_free(q, air=True)

    def classify(self, Q: Any) -> np.ndarray:
        """Why each configuration is rejected: 0 free, 1 self-collision, ``2 + k`` environment shape k.

        The reported reason is the first one that holds in evaluation order: halfspaces (floors), self
        pairs, environment primitives, meshes (each in environment order); a configuration that both
        self-collides and hits a mesh reports 1.

        Args:
            Q: joint configurations (M, 6) [rad].

        Returns:
            int64 (M,) codes; environment names in :attr:`env_names`.
        """
        Qa = self._Q(Q)
        m, d, gm, bp = self._model, self._data, self._gm, self._bp
        out = np.zeros(Qa.shape[0], dtype=np.int64)
        todo: Any = range(Qa.shape[0])
        groups = self._groups
        start = np.zeros(Qa.shape[0], dtype=np.int64)
        if self.broadphase is not None:  # decides what its bounds can; the rest below, exactly
            out, first = self.broadphase.classify(Qa, first_open=True)
            todo = np.flatnonzero(out == UNDECIDED).tolist()
            out[todo] = FREE
            # the groups before the first open one are certainly free: coal need not check them
            index = {code: i for i, (code, _) in enumerate(groups)}
            start[todo] = [index[c] for c in first[todo].tolist()]
        cc = pin.computeCollisions
        for i in todo:
            q = Qa[i]
            if cc(m, d, bp, q, True):  # broadphase first (fast for free configurations)
                for code, gdg in groups[start[i] :]:  # then reason by reason, in evaluation order
                    if cc(m, d, gm, gdg, q, True):
                        out[i] = code
                        break
        return out

    def colliding_pairs(self, q: Any, *, air: bool = False) -> list[tuple[str, str]]:
        """Names of ALL colliding geometry pairs at q (6,) [rad] (diagnostics; no early exit).

        ``air``: the pairs of the air check (the tool's tip included).
        """
        qa = np.ascontiguousarray(q, dtype=float)
        if qa.shape != (6,):
            raise ValueError(
                "pipeline.robot.collision.CollisionWorld.colliding_pairs: q must have shape (6,), "
                f"got {qa.shape}"
            )
        gm, gd = (self._gm_air, self._gd_air) if air else (self._gm, self._gd)
        pin.computeCollisions(self._model, self._data, gm, gd, qa, False)
        go = gm.geometryObjects
        out = []
        for p, cp in enumerate(gm.collisionPairs):
            if gd.collisionResults[p].isCollision():
                out.append((go[cp.first].name, go[cp.second].name))
        return out

    def geometry_poses(self, q: Any) -> dict[str, np.ndarray]:
        """World poses (4, 4) of every geometry object at q (6,) [rad], tip included (pictures, tests)."""
        qa = np.ascontiguousarray(q, dtype=float)
        gm, gd = self._gm_air, self._gd_air
        pin.updateGeometryPlacements(self._model, self._data, gm, gd, qa)
        return {g.name: gd.oMg[i].homogeneous.copy() for i, g in enumerate(gm.geometryObjects)}


def _rebuild(
    robot: Robot,
    tool: Tool,
    shapes: tuple[Shape, ...],
    margin: float,
    self_margin: float,
    broadphase: bool = True,
):
    return CollisionWorld(robot, tool, shapes, margin, self_margin=self_margin, broadphase=broadphase)


__all__ = ["CollisionWorld", "FREE", "SELF", "ENV0", "environment_geometry", "tip_geometry"]
