"""Broadphase: the same classify codes as coal alone, sound bounds, on the tee and other cells/robots.

Oracles are independent of the broadphase: ``CollisionWorld(..., broadphase=False)`` (coal only),
pinocchio/coal pair distances, trimesh surface distances and brute-force segment sampling.
"""

from __future__ import annotations

import pickle

import numpy as np
import pinocchio as pin
import pytest
import trimesh

from pipeline.app import planner
from pipeline.cell.load import load_spec
from pipeline.geometry.shapes import Shape
from pipeline.geometry.transforms import inv_T, make_T
from pipeline.resources import list_robots, workpieces_dir
from pipeline.robot.broadphase import UNDECIDED, DistanceGrid, mesh_grids, segment_distance
from pipeline.robot.collision import FREE, SELF, CollisionWorld
from pipeline.robot.description import load_tool
from pipeline.robot.ik import expand_shifts
from pipeline.robot.model import load_robot

FLOOR = Shape("floor", "halfspace")


@pytest.fixture(scope="module")
def tee():
    return planner.load_context(load_spec(workpieces_dir() / "tee.yaml"))


@pytest.fixture(scope="module")
def tee_oracle(tee):
    w = tee.world
    return CollisionWorld(
        tee.robot, tee.tool, w.shapes, w.margin, self_margin=w.self_margin, broadphase=False
    )


def ik_configs(robot, tool, Ts_world_tcp):
    """Every in-limits physical IK branch (M, 6) [rad] of TCP poses (N, 4, 4), as compute_candidates."""
    Ts = inv_T(robot.T_world_base) @ Ts_world_tcp @ inv_T(tool.T_tool0_tcp)
    q, ok = robot.ik_branches(Ts)
    qv = q[ok]
    _, parent = expand_shifts(qv, robot.lower, robot.upper)
    return qv[np.unique(parent)]


def near_poses(T, rng, n, shift=0.03, tilt=0.4):
    """n poses (n, 4, 4) around poses T (N, 4, 4): random shifts [m] and tilts [rad] (close contacts)."""
    out = T[rng.integers(0, len(T), n)].copy()
    out[:, :3, 3] += rng.uniform(-shift, shift, (n, 3))
    for i in range(n):
        ax = rng.normal(size=3)
        ax *= rng.uniform(0, tilt) / np.linalg.norm(ax)
        out[i, :3, :3] = out[i, :3, :3] @ pin.exp3(ax)
    return out


def coal_pair_distances(world, Q):
    """Exact (coal) distance of every checked pair (M, n_pairs) [m], in world.pair_names order."""
    gm = world._gm
    gd = pin.GeometryData(gm)
    out = np.empty((len(Q), len(gm.collisionPairs)))
    for i, q in enumerate(Q):
        pin.computeDistances(world._model, world._data, gm, gd, q)
        out[i] = [r.min_distance for r in gd.distanceResults]
    return out


def clearances(world):
    return np.where(world._pair_code == SELF, world.self_margin, world.margin)


# ---- the tee: candidates, near-part and uniform configurations ----------------------------------------


def test_tee_same_codes_and_decided_fraction(tee, tee_oracle):
    w, robot, tool = tee.world, tee.robot, tee.tool
    assert w.broadphase is not None
    rng = np.random.default_rng(0)
    seam = tee.seams[0].T_world_tcp
    cand = ik_configs(robot, tool, seam)
    near = ik_configs(robot, tool, near_poses(seam, rng, 600))
    uni = rng.uniform(robot.lower, robot.upper, (3000, 6))
    Q = np.concatenate([cand, near, uni])
    assert len(Q) >= 5000
    on, off = w.classify(Q), tee_oracle.classify(Q)
    assert np.array_equal(on, off)
    assert np.array_equal(w.check(Q), off != FREE)
    assert len(set(off.tolist())) == 5  # free, self and each of the three environment shapes
    decided = w.broadphase.classify(cand) != UNDECIDED
    print(f"tee candidates decided by the broadphase: {decided.mean():.1%} of {len(cand)}")
    assert decided.mean() >= 0.8
    assert (w.broadphase.classify(uni) != UNDECIDED).mean() >= 0.9


def test_tee_bounds_are_sound(tee):
    w, robot, tool = tee.world, tee.robot, tee.tool
    rng = np.random.default_rng(1)
    seam = tee.seams[0].T_world_tcp
    Q = np.concatenate(
        [
            ik_configs(robot, tool, seam)[::3],
            ik_configs(robot, tool, near_poses(seam, rng, 200)),
            rng.uniform(robot.lower, robot.upper, (300, 6)),
        ]
    )
    lo, up = w.broadphase.pair_bounds(Q)
    d = coal_pair_distances(w, Q) - clearances(w)
    tol = 1e-6
    assert (lo <= d + tol).all(), float((lo - d).max())
    hit = up < 0
    assert (d[hit] < tol).all()
    assert hit.any() and (lo > 0).mean() > 0.5
    # every configuration the broadphase calls FREE clears every pair (coal distance >= clearance)
    free = w.broadphase.classify(Q) == FREE
    assert free.any() and (d[free] >= 0).all()


def test_candidates_classify_each_physical_branch_once(tee, monkeypatch):
    """compute_candidates classifies the physical branches, never their 2 pi twins."""
    seen = []
    orig = CollisionWorld.classify

    def spy(self, Q):
        seen.append(len(Q))
        return orig(self, Q)

    monkeypatch.setattr(CollisionWorld, "classify", spy)
    c = planner._candidates_fn(tee)(tee.seams[0].T_world_tcp)
    tot = c.reason_totals()
    assert seen[0] == sum(v for k, v in tot.items() if k not in ("no_ik", "limits", "singular"))
    # then only the branches that hit the united part, once more, to name the body they touch
    on_part = sum(tot.get(f"collision:{b}", 0) for b in ("part", *tee.bodies.env_names))
    assert seen[1:] == ([on_part] if on_part else [])
    assert c.q.shape[0] > tot["valid"]  # the 2 pi twins came after the check


# ---- every environment kind, margins, other robots ----------------------------------------------------


def _obstacles(rng, scale: float = 1.0):
    # a tilted wall, solid beyond x ~ 0.75 m (times scale: the arm's size relative to a UR5's)
    wall = make_T(pin.exp3(np.array([0.0, -0.5 * np.pi + 0.2, 0.1])), [0.75 * scale, 0.0, 0.0])
    shapes = [FLOOR, Shape("wall", "halfspace", wall)]
    for i in range(6):
        p = rng.uniform([-0.6, -0.6, 0.05], [0.6, 0.6, 0.8]) * scale
        R = pin.exp3(rng.normal(size=3))
        kind = ["sphere", "box", "capsule", "cylinder", "box", "cylinder"][i]
        if kind == "sphere":
            shapes.append(Shape(f"o{i}", kind, make_T(R, p), radius=float(rng.uniform(0.03, 0.15))))
        elif kind == "box":
            shapes.append(Shape(f"o{i}", kind, make_T(R, p), size=tuple(rng.uniform(0.05, 0.3, 3))))
        else:
            shapes.append(
                Shape(f"o{i}", kind, make_T(R, p), radius=0.05, length=float(rng.uniform(0.1, 0.4)))
            )
    m = trimesh.creation.annulus(r_min=0.05, r_max=0.12, height=0.2)
    shapes.append(
        Shape(
            "ring",
            "mesh",
            make_T(p=rng.uniform([0.3, -0.3, 0.1], [0.5, 0.3, 0.3])),
            vertices=m.vertices,
            faces=m.faces,
        )
    )
    return shapes


@pytest.mark.parametrize("name", list_robots())  # every bundled robot, of every kinematic family
def test_every_shape_kind_and_robot_same_codes(name):
    robot, tool = load_robot(name), load_tool("torch22")
    rng = np.random.default_rng(sum(map(ord, name)))
    shapes = _obstacles(rng, max(1.0, robot.reach / load_robot("ur5").reach))
    kw = {"margin": 0.01, "self_margin": 0.004}
    w = CollisionWorld(robot, tool, shapes, **kw)
    assert w.broadphase is not None
    w0 = CollisionWorld(robot, tool, shapes, broadphase=False, **kw)
    Q = rng.uniform(robot.lower, robot.upper, (2500, 6))
    # configurations with the torch at the ring: IK of poses on its surface
    ring = shapes[-1]
    v = ring.vertices[rng.integers(0, len(ring.vertices), 300)] + ring.T_world_shape[:3, 3]
    T = np.stack([make_T(pin.exp3(rng.normal(size=3)), p) for p in v])
    Q = np.concatenate([Q, ik_configs(robot, tool, T)])
    on, off = w.classify(Q), w0.classify(Q)
    assert np.array_equal(on, off)
    assert len(set(off.tolist())) >= 6
    # the bundled industrial arms' fat base cylinders count as capsules here (bulging over the shoulder):
    # their self pairs are mostly left to coal (a speed limitation, not a correctness one)
    assert (w.broadphase.classify(Q) != UNDECIDED).mean() >= (0.7 if robot.family != "opw" else 0.15)
    lo, up = w.broadphase.pair_bounds(Q[:300])
    d = coal_pair_distances(w, Q[:300]) - clearances(w)
    assert (lo <= d + 1e-6).all() and (d[up < 0] < 1e-6).all()


def test_moved_part_reuses_its_grids_and_gives_the_same_codes(tee):
    """``seamplan place`` moves the part (its pose, not its vertices): the grids live in its frame."""
    w, robot, tool = tee.world, tee.robot, tee.tool
    k = w.env_names.index("part")
    T = make_T(pin.exp3(np.array([0.0, 0.0, 0.3])), [0.05, -0.04, 0.01])
    moved = [
        Shape(s.name, s.kind, T @ s.T_world_shape, vertices=s.vertices, faces=s.faces)
        if s.kind == "mesh"
        else s
        for s in w.shapes
    ]
    w2 = CollisionWorld(robot, tool, moved, w.margin)
    w0 = CollisionWorld(robot, tool, moved, w.margin, broadphase=False)
    rng = np.random.default_rng(9)
    seam = T @ tee.seams[0].T_world_tcp
    Q = np.concatenate(
        [ik_configs(robot, tool, near_poses(seam, rng, 400)), rng.uniform(robot.lower, robot.upper, (800, 6))]
    )
    assert np.array_equal(w2.classify(Q), w0.classify(Q))
    grids = w2.broadphase.grids_of(k)
    again = CollisionWorld(robot, tool, w.shapes, w.margin).broadphase.grids_of(k)  # unmoved: same grids
    assert all(
        np.array_equal(a.lower, b.lower) and np.array_equal(a.origin, b.origin)
        for a, b in zip(again, grids, strict=True)
    )
    assert (w2.broadphase.classify(Q) != UNDECIDED).mean() >= 0.8


def test_cylinder_tool_is_conservative(ur5):
    """A tool made of cylinders: the capsule bound may free, never collide (except vs halfspaces)."""
    torch = load_tool("torch22")
    cyl = [type(s)(s.name, s.link, "cylinder", s.radius, s.p0, s.p1) for s in torch.shapes]
    tool = type(torch)(torch.name, torch.path, torch.description, torch.T_tool0_tcp, tuple(cyl))
    rng = np.random.default_rng(5)
    shapes = _obstacles(rng)
    w = CollisionWorld(ur5, tool, shapes, margin=0.005)
    w0 = CollisionWorld(ur5, tool, shapes, margin=0.005, broadphase=False)
    Q = rng.uniform(ur5.lower, ur5.upper, (2000, 6))
    assert np.array_equal(w.classify(Q), w0.classify(Q))


@pytest.fixture(scope="module")
def ur5():
    return load_robot("ur5")


def test_chain_mismatch_falls_back_to_coal(ur5, monkeypatch):
    """A robot whose pinocchio model the chain does not reproduce gets no broadphase (coal only)."""
    from pipeline.robot import broadphase as bpm

    orig = bpm.Broadphase._ends
    monkeypatch.setattr(bpm.Broadphase, "_ends", lambda self, Q: tuple(x + 1e-6 for x in orig(self, Q)))
    torch = load_tool("torch22")
    w = CollisionWorld(ur5, torch, [FLOOR])
    assert w.broadphase is None
    Q = np.random.default_rng(10).uniform(ur5.lower, ur5.upper, (200, 6))
    assert np.array_equal(w.classify(Q), CollisionWorld(ur5, torch, [FLOOR], broadphase=False).classify(Q))


def test_flag_pickle_and_check(ur5):
    torch = load_tool("torch22")
    w = CollisionWorld(ur5, torch, [FLOOR], broadphase=False)
    assert w.broadphase is None
    assert pickle.loads(pickle.dumps(w)).broadphase is None
    w2 = pickle.loads(pickle.dumps(CollisionWorld(ur5, torch, [FLOOR])))
    assert w2.broadphase is not None
    Q = np.random.default_rng(6).uniform(ur5.lower, ur5.upper, (500, 6))
    assert np.array_equal(w2.check(Q), w.check(Q))
    assert np.array_equal(w2.classify(np.zeros((0, 6))), np.zeros(0, dtype=np.int64))


# ---- kernels ------------------------------------------------------------------------------------------


def test_segment_distance_against_sampling():
    rng = np.random.default_rng(7)
    P = rng.normal(size=(200, 4, 3)) * 0.2
    P[:50, 1] = P[:50, 0]  # points
    P[50:100, 3] = P[50:100, 2]
    P[100:120, 2:] = P[100:120, :2] + [0.01, 0.0, 0.0]  # parallel
    d = segment_distance(P[:, 0], P[:, 1], P[:, 2], P[:, 3])
    t = np.linspace(0, 1, 401)
    for i in range(len(P)):
        a = P[i, 0] + t[:, None] * (P[i, 1] - P[i, 0])
        b = P[i, 2] + t[:, None] * (P[i, 3] - P[i, 2])
        brute = np.linalg.norm(a[:, None] - b[None], axis=-1).min()
        assert d[i] <= brute + 1e-12
        step = (np.linalg.norm(P[i, 1] - P[i, 0]) + np.linalg.norm(P[i, 3] - P[i, 2])) / 400
        assert brute - d[i] <= step + 1e-12


def test_distance_grid_brackets_the_surface_distance(tee):
    part = tee.world.shapes[tee.world.env_names.index("part")]
    T = part.T_world_shape
    v = part.vertices @ T[:3, :3].T + T[:3, 3]
    tri = v[part.faces]
    coarse, fine = mesh_grids(tri, 0.12)
    assert isinstance(fine, DistanceGrid) and np.prod(fine.shape) <= 2e6 and np.prod(coarse.shape) <= 2e6
    m = trimesh.Trimesh(v, part.faces, process=False)
    rng = np.random.default_rng(8)
    X = np.concatenate(
        [
            rng.uniform(v.min(0) - 0.15, v.max(0) + 0.15, (1500, 3)),
            m.sample(1500, seed=3) + rng.normal(scale=0.01, size=(1500, 3)),
        ]
    )
    _, d, _ = trimesh.proximity.closest_point(m, X)
    for g in (coarse, fine):
        lo, up = g.bounds(X)
        assert (lo <= d + 1e-9).all()
        assert (up >= d - 1e-9).all()
        inside = np.abs(X - np.clip(X, g.origin, g.origin + g.h * (np.array(g.shape) - 1))).max(1) == 0
        near = (d < 0.8 * g.reach) & inside
        # tight where the grid reaches: 2 (cover + snap) + the node gap, cover <= h / (2 sqrt 3)
        assert near.sum() > 1000 and (d[near] - lo[near]).max() < 3.5 * g.h
