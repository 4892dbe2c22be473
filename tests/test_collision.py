"""Collision world: known collisions, a numpy capsule oracle, monotonicity, classify consistency."""

from __future__ import annotations

import pickle

import numpy as np
import pytest
import trimesh

from pipeline.errors import SpecError
from pipeline.geometry.shapes import Shape
from pipeline.geometry.transforms import make_T
from pipeline.robot.collision import ENV0, FREE, SELF, CollisionWorld
from pipeline.robot.description import LINK_NAMES, load_tool
from pipeline.robot.model import load_robot

FLOOR = Shape("floor", "halfspace")


@pytest.fixture(scope="module")
def ur5():
    return load_robot("ur5")


@pytest.fixture(scope="module")
def torch():
    return load_tool("torch22")


# ---- independent oracle: segment-segment distances in numpy ------------------------------------


def seg_dist(a0, a1, b0, b1):
    """Distance between segments a0-a1 and b0-b1 (Ericson, Real-Time Collision Detection 5.1.9)."""
    d1, d2, r = a1 - a0, b1 - b0, a0 - b0
    a, e, f = d1 @ d1, d2 @ d2, d2 @ r
    c, b = d1 @ r, d1 @ d2
    den = a * e - b * b
    s = np.clip((b * f - c * e) / den, 0.0, 1.0) if den > 1e-15 else 0.0
    t = (b * s + f) / e
    if t < 0.0:
        t, s = 0.0, np.clip(-c / a, 0.0, 1.0)
    elif t > 1.0:
        t, s = 1.0, np.clip((b - c) / a, 0.0, 1.0)
    return float(np.linalg.norm(a0 + s * d1 - (b0 + t * d2)))


def world_segments(robot, tool, q):
    """{full name: (kind, radius, p0, p1)} of every primitive in the world at q."""
    poses = robot.link_poses(q)
    out = {}
    for s in robot.shapes:
        T = poses[s.link]
        out[s.full_name] = (s.kind, s.radius, T[:3, :3] @ s.p0 + T[:3, 3], T[:3, :3] @ s.p1 + T[:3, 3])
    T = poses["tool0"]
    for s in tool.shapes:
        out[f"tool/{s.name}"] = (s.kind, s.radius, T[:3, :3] @ s.p0 + T[:3, 3], T[:3, :3] @ s.p1 + T[:3, 3])
    return out


def expected_pairs(robot, tool):
    """Pairs the module docstring promises: link pairs minus disabled, tool vs links but wrist_3, floor."""
    off = {frozenset(p) for p in robot.disabled_pairs}
    prims = [(s.link, s.full_name) for s in robot.shapes]
    pairs = {
        frozenset((na, nb))
        for i, (la, na) in enumerate(prims)
        for lb, nb in prims[i + 1 :]
        if la != lb and frozenset((la, lb)) not in off
    }
    pairs |= {
        frozenset((f"tool/{t.name}", n)) for t in tool.shapes for link, n in prims if link != "wrist_3_link"
    }
    moving = [n for link, n in prims if link not in ("base_link", "shoulder_link")]
    pairs |= {frozenset((n, "floor")) for n in moving + [f"tool/{t.name}" for t in tool.shapes]}
    return pairs


def oracle(robot, tool, q):
    """Self + floor collision from segment distances; None when the base cylinder makes it ambiguous."""
    seg = world_segments(robot, tool, q)
    verdict = False
    for na, nb in sorted(tuple(sorted(p, key=lambda x: x == "floor")) for p in expected_pairs(robot, tool)):
        if nb == "floor":
            _, r, p0, p1 = seg[na]
            if min(p0[2], p1[2]) - r <= 1e-9:
                verdict = True
            continue
        ka, ra, a0, a1 = seg[na]
        kb, rb, b0, b1 = seg[nb]
        dist = seg_dist(a0, a1, b0, b1) - ra - rb
        if ka == "cylinder" or kb == "cylinder":
            # the capsule around the cylinder contains it; the capsule shortened by r is inside it
            ca, cb = (a0, a1) if ka == "cylinder" else (b0, b1)
            u = (cb - ca) / np.linalg.norm(cb - ca)
            rc = ra if ka == "cylinder" else rb
            inner = (ca + rc * u, cb - rc * u)
            other = (b0, b1) if ka == "cylinder" else (a0, a1)
            d_in = seg_dist(*inner, *other) - ra - rb
            if d_in <= -1e-6:
                verdict = True
            elif dist <= 1e-6:
                return None
            continue
        if abs(dist) < 1e-6:
            return None
        verdict = verdict or dist < 0
    return verdict


# ---- hand-made configurations ------------------------------------------------------------------


@pytest.mark.parametrize("name", ["ur5", "ur5e", "ur10e", "ur5_calibrated"])
def test_home_is_free_with_floor(name, torch):
    robot = load_robot(name)
    w = CollisionWorld(robot, torch, [FLOOR])
    assert w.is_free(robot.home) is True
    assert w.colliding_pairs(robot.home) == []
    assert w.classify(robot.home[None]).tolist() == [FREE]
    assert w.static_contacts == ("floor",)  # the base stands on it


def test_elbow_into_floor(ur5, torch):
    w = CollisionWorld(ur5, torch, [FLOOR])
    q = np.array([0.0, 0.6, 0.0, 0.0, 0.0, 0.0])  # upper arm tilted 0.6 rad below horizontal
    elbow = ur5.link_poses(q)["forearm_link"][:3, 3]
    assert elbow[2] < -0.1  # the elbow axis itself is below the floor: must collide
    assert w.check(q[None]).tolist() == [True]
    assert w.classify(q[None]).tolist() == [ENV0 + 0]
    pairs = w.colliding_pairs(q)
    assert ("forearm_link/elbow", "floor") in pairs or ("upper_arm_link/tube", "floor") in pairs


def test_wrist_into_forearm_is_self_collision(ur5, torch):
    # forearm horizontal, wrist 1 at 45 deg, wrist 2 folded by pi: the wrist 3 housing lies on the tube
    q = np.array([0.0, -np.pi / 2, np.pi / 2, np.pi / 4, -np.pi, 0.0])
    seg = world_segments(ur5, load_tool("flange"), q)
    _, r3, a0, a1 = seg["wrist_3_link/housing"]
    _, rf, b0, b1 = seg["forearm_link/tube"]
    assert seg_dist(a0, a1, b0, b1) - r3 - rf < -0.01  # oracle: 1 cm penetration
    for tool in (load_tool("flange"), torch):
        w = CollisionWorld(ur5, tool, [FLOOR])
        assert w.classify(q[None]).tolist() == [SELF]
        assert ("forearm_link/tube", "wrist_3_link/housing") in w.colliding_pairs(q)


def test_torch_into_sphere_and_weld_pool_is_free(ur5, torch):
    q = ur5.home
    T0 = ur5.fk_tool0(q)
    on_body = T0[:3, :3] @ [0.0, 0.0, 0.10] + T0[:3, 3]  # a point on the torch body axis
    ball = Shape("ball", "sphere", make_T(p=on_body), radius=0.01)
    w = CollisionWorld(ur5, torch, [FLOOR, ball])
    assert w.classify(q[None]).tolist() == [ENV0 + 1]
    assert w.colliding_pairs(q) == [("tool/body", "ball")]
    # the weld pool: a 10 mm sphere at the TCP and the part surface through the TCP, normal to the
    # nozzle axis, do not collide (the neck capsule stops 28 mm short of the TCP)
    T_tcp = ur5.fk_tcp(q, torch)
    pool = Shape("pool", "sphere", make_T(p=T_tcp[:3, 3]), radius=0.01)
    plate = Shape("plate", "box", T_tcp @ make_T(p=[0.0, 0.0, 0.01]), size=(0.3, 0.3, 0.02))
    w2 = CollisionWorld(ur5, torch, [FLOOR, pool, plate])
    assert w2.is_free(q) is True
    # ... but with the surface 35 mm closer to the torch (7 mm into the nozzle model) it does
    plate_close = Shape("plate", "box", T_tcp @ make_T(p=[0.0, 0.0, 0.01 - 0.035]), size=(0.3, 0.3, 0.02))
    w3 = CollisionWorld(ur5, torch, [FLOOR, plate_close])
    assert w3.classify(q[None]).tolist() == [ENV0 + 1]
    assert w3.colliding_pairs(q) == [("tool/neck", "plate")]


# ---- oracle, monotonicity, consistency ----------------------------------------------------------


def test_check_agrees_with_numpy_oracle(ur5, torch):
    w = CollisionWorld(ur5, torch, [FLOOR])
    # the shoulder (it only spins) vs the floor is q-independent: checked once, not per q
    # tool primitives on the flange axis (x = y = 0 in tool0, the wrist_3 axis) only turn about their own
    # axis relative to wrist_2_link: constant distance, dropped (the oracle below still checks them)
    on_axis = [t for t in torch.shapes if np.allclose(t.p0[:2], 0.0) and np.allclose(t.p1[:2], 0.0)]
    constant = {
        frozenset((f"tool/{t.name}", s.full_name))
        for t in on_axis
        for s in ur5.shapes
        if s.link == "wrist_2_link"
    }
    assert constant and w.mounted_contacts == ()
    assert {frozenset(p) for p in w.pair_names} == expected_pairs(ur5, torch) - constant
    rng = np.random.default_rng(10)
    Q = rng.uniform(ur5.lower, ur5.upper, (1500, 6))
    got = w.check(Q)
    n_cmp = 0
    for q, g in zip(Q, got, strict=True):
        o = oracle(ur5, torch, q)
        if o is None:
            continue
        n_cmp += 1
        assert g == o, q
    assert n_cmp > 1400
    assert 0.1 < got.mean() < 0.95  # both outcomes well represented


@pytest.mark.parametrize("name", ["ur5", "ur5e", "ur10e", "ur5_calibrated"])
def test_disabled_pairs_never_collide(name):
    """The non-adjacent disabled pairs of robot.yaml are geometrically apart for any q (sampled)."""
    robot = load_robot(name)
    flange = load_tool("flange")
    adjacent = {frozenset(p) for p in zip(LINK_NAMES[:-1], LINK_NAMES[1:], strict=True)}
    claimed = [p for p in robot.disabled_pairs if frozenset(p) not in adjacent]
    assert len(claimed) == 3
    rng = np.random.default_rng(11)
    worst = np.inf
    for q in rng.uniform(robot.lower, robot.upper, (1500, 6)):
        seg = world_segments(robot, flange, q)
        for la, lb in claimed:
            for na, (_, ra, a0, a1) in seg.items():
                if not na.startswith(la + "/"):
                    continue
                for nb, (_, rb, b0, b1) in seg.items():
                    if nb.startswith(lb + "/"):  # cylinders are inside their capsule: conservative
                        worst = min(worst, seg_dist(a0, a1, b0, b1) - ra - rb)
    assert worst > 0.0


def _random_obstacles(rng, n):
    out = []
    for i in range(n):
        p = rng.uniform([-0.8, -0.8, 0.0], [0.8, 0.8, 0.9])
        kind = rng.choice(["sphere", "box", "capsule"])
        if kind == "sphere":
            out.append(Shape(f"o{i}", "sphere", make_T(p=p), radius=float(rng.uniform(0.03, 0.15))))
        elif kind == "box":
            out.append(Shape(f"o{i}", "box", make_T(p=p), size=tuple(rng.uniform(0.05, 0.3, 3))))
        else:
            out.append(
                Shape(f"o{i}", "capsule", make_T(p=p), radius=0.04, length=float(rng.uniform(0.1, 0.4)))
            )
    return out


def _mesh_shape(name, centre, radius, subdiv=3):
    m = trimesh.creation.icosphere(subdivisions=subdiv, radius=radius)
    return Shape(name, "mesh", make_T(p=centre), vertices=m.vertices, faces=m.faces)


def test_adding_obstacles_never_frees(ur5, torch):
    rng = np.random.default_rng(12)
    Q = rng.uniform(ur5.lower, ur5.upper, (600, 6))
    for trial in range(4):
        obs = _random_obstacles(rng, 4)
        if trial % 2:
            obs.append(_mesh_shape("part", rng.uniform([0.3, -0.3, 0.1], [0.6, 0.3, 0.4]), 0.12))
        prev = CollisionWorld(ur5, torch, [FLOOR]).check(Q)
        for k in range(1, len(obs) + 1):
            cur = CollisionWorld(ur5, torch, [FLOOR, *obs[:k]]).check(Q)
            assert not (prev & ~cur).any()
            prev = cur


def test_margin_never_frees(ur5, torch):
    rng = np.random.default_rng(13)
    Q = rng.uniform(ur5.lower, ur5.upper, (800, 6))
    shapes = [FLOOR, *_random_obstacles(rng, 3), _mesh_shape("part", [0.5, 0.0, 0.2], 0.12)]
    prev = None
    counts = []
    for margin in (0.0, 0.005, 0.02, 0.05):
        cur = CollisionWorld(ur5, torch, shapes, margin=margin).check(Q)
        counts.append(int(cur.sum()))
        if prev is not None:
            assert not (prev & ~cur).any()
        prev = cur
    assert counts[-1] > counts[0]  # the margin does something
    prev = None
    for sm in (0.0, 0.003, 0.008):
        cur = CollisionWorld(ur5, torch, [], self_margin=sm).check(Q)
        if prev is not None:
            assert not (prev & ~cur).any()
        prev = cur


def test_classify_consistent_with_check_and_pairs(ur5, torch):
    rng = np.random.default_rng(14)
    shapes = [FLOOR, *_random_obstacles(rng, 3), _mesh_shape("part", [0.45, 0.1, 0.25], 0.15)]
    w = CollisionWorld(ur5, torch, shapes, margin=0.01)
    Q = rng.uniform(ur5.lower, ur5.upper, (1000, 6))
    coll = w.check(Q)
    cls = w.classify(Q)
    assert np.array_equal(cls != FREE, coll)
    assert len(set(cls.tolist())) >= 4  # free, self and several environment shapes occur
    env = set(w.env_names)
    for q, c in zip(Q[:300], cls[:300], strict=True):
        pairs = w.colliding_pairs(q)
        assert bool(pairs) == (c != FREE)
        assert w.is_free(q) is bool(c == FREE)
        if c == SELF:
            assert any(a not in env and b not in env for a, b in pairs)
        elif c >= ENV0:
            assert any(w.env_names[c - ENV0] in (a, b) for a, b in pairs)


def test_reach_culling_drops_only_unreachable_pairs(ur5, torch):
    far = Shape("far", "sphere", make_T(p=[5.0, 0.0, 0.0]), radius=0.5)
    near = Shape("near", "sphere", make_T(p=[0.5, 0.0, 0.3]), radius=0.1)
    w = CollisionWorld(ur5, torch, [far, near])
    assert not any("far" in p for p in w.pair_names)
    paired = {a for a, b in w.pair_names if b == "near"}
    # every moving primitive except the shoulder housing (it only spins within 0.2 m of the shoulder)
    assert paired == {*(s.full_name for s in ur5.shapes[2:]), "tool/body", "tool/neck"}
    assert w.n_culled_pairs == 9 + 1


def test_pickle_and_bad_arguments(ur5, torch):
    w = CollisionWorld(ur5, torch, [FLOOR, _mesh_shape("part", [0.5, 0.0, 0.2], 0.1)], margin=0.01)
    w2 = pickle.loads(pickle.dumps(w))
    Q = np.random.default_rng(15).uniform(-3, 3, (200, 6))
    assert np.array_equal(w.classify(Q), w2.classify(Q))
    with pytest.raises(SpecError, match="margin"):
        CollisionWorld(ur5, torch, [FLOOR], margin=-0.01)
    with pytest.raises(SpecError, match="duplicate"):
        CollisionWorld(ur5, torch, [FLOOR, FLOOR])
    with pytest.raises(SpecError, match="radius"):
        CollisionWorld(ur5, torch, [Shape("s", "sphere")])
    with pytest.raises(ValueError, match=r"\(M, 6\)"):
        w.check(np.zeros((3, 5)))
