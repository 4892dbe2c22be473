"""OPW parameter sets against the ROS-Industrial URDF chains they are meant to reproduce.

Oracle: ``tests/data/rosi_chains.json``, the base_link -> tool0 joint chains (origin xyz/rpy, axis,
limits) and OPW parameter files copied from the ROS-Industrial support packages (``source`` /
``opw_source`` in each entry name repository, commit and path). The chain FK is written here as
the URDF defines it (parent->child = origin(xyz, rpy) then a rotation about ``axis`` by ``q``), not
with the formula in ``pipeline.robot.opw``. The bundled ``robots/<name>/robot.yaml`` files must
carry exactly those names, limits and OPW values.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml

from pipeline.robot.opw import OpwParameters, opw_fk, opw_ik

ROOT = Path(__file__).resolve().parents[1]
CHAINS = json.loads((ROOT / "tests" / "data" / "rosi_chains.json").read_text())
NAMES = sorted(CHAINS)
TWO_PI = 2.0 * np.pi
N_SAMPLES = 600
POS_TOL = 1e-9  # [m]


def _rot(axis, t: float) -> np.ndarray:
    """Rodrigues rotation about the (normalised) axis by t [rad]."""
    a = np.asarray(axis, dtype=float)
    a = a / np.linalg.norm(a)
    K = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
    return np.eye(3) + np.sin(t) * K + (1.0 - np.cos(t)) * K @ K


def _rpy(r: float, p: float, y: float) -> np.ndarray:
    """URDF origin rpy: fixed-axis roll about x, then pitch about y, then yaw about z."""
    return _rot((0, 0, 1), y) @ _rot((0, 1, 0), p) @ _rot((1, 0, 0), r)


def _chain_fk(joints: list[dict], q) -> np.ndarray:
    """tool0 in base_link: the URDF joint transforms multiplied from the root."""
    T = np.eye(4)
    i = 0
    for j in joints:
        J = np.eye(4)
        J[:3, :3] = _rpy(*j["rpy"])
        J[:3, 3] = j["xyz"]
        T = T @ J
        if j["type"] == "revolute":
            R = np.eye(4)
            R[:3, :3] = _rot(j["axis"], q[i])
            T = T @ R
            i += 1
    assert i == 6
    return T


def _params(name: str) -> OpwParameters:
    o = CHAINS[name]["opw"]
    keys = ("a1", "a2", "b", "c1", "c2", "c3", "c4", "offsets", "sign_corrections")
    return OpwParameters(**{k: o[k] for k in keys})


def _revolute(name: str) -> list[dict]:
    return [j for j in CHAINS[name]["joints"] if j["type"] == "revolute"]


def _limits(name: str) -> tuple[np.ndarray, np.ndarray]:
    rev = _revolute(name)
    return np.array([j["lower"] for j in rev]), np.array([j["upper"] for j in rev])


def _file_rounding(name: str) -> float:
    """Largest deviation of an angle in the files (fixed-joint rpy, OPW offsets) from a multiple of pi/2.

    The files write e.g. pi/2 as 1.57079632679 (KUKA offsets, ABB tool0) or 1.570796 (MH12 tool0),
    so the two descriptions can only agree to that rounding in orientation.
    """
    angles = [a for j in CHAINS[name]["joints"] if j["type"] == "fixed" for a in j["rpy"]]
    angles += CHAINS[name]["opw"]["offsets"]
    q = np.pi / 2
    return max(abs(a - round(a / q) * q) for a in angles)


def _samples(name: str, seed: int = 7) -> tuple[np.ndarray, np.ndarray]:
    lo, hi = _limits(name)
    Q = np.random.default_rng(seed).uniform(lo, hi, (N_SAMPLES, 6))
    return Q, np.array([_chain_fk(CHAINS[name]["joints"], q) for q in Q])


def test_chains_are_complete():
    assert NAMES == sorted(["abb_irb2400", "fanuc_m10ia", "kuka_kr10_r1420", "kuka_kr6_r700", "yaskawa_mh12"])
    for name in NAMES:
        joints = CHAINS[name]["joints"]
        assert joints[0]["parent"] == "base_link" and joints[-1]["child"] == "tool0"
        assert all(a["child"] == b["parent"] for a, b in zip(joints[:-1], joints[1:], strict=True))
        assert len(_revolute(name)) == 6
        assert "@" in CHAINS[name]["source"] and CHAINS[name]["opw_source"]


@pytest.mark.parametrize("name", NAMES)
def test_opw_fk_equals_rosi_chain(name):
    Q, T_rosi = _samples(name)
    T = opw_fk(_params(name), Q)
    dp = np.abs(T[:, :3, 3] - T_rosi[:, :3, 3]).max()
    dR = np.abs(T[:, :3, :3] - T_rosi[:, :3, :3]).max()
    rot_tol = 1e-9 + 2.0 * _file_rounding(name)
    assert dp < POS_TOL, (name, dp)
    assert dR < rot_tol, (name, dR, rot_tol)


@pytest.mark.parametrize("name", NAMES)
def test_opw_ik_of_rosi_poses_contains_generating_q(name):
    P = _params(name)
    Q, T_rosi = _samples(name, seed=8)
    q, valid = opw_ik(P, T_rosi)
    # away from the wrist singularity (OPW t5 = 0, pi), where t4/t6 are ill-conditioned and the
    # orientation rounding of the files is amplified by 1/|sin t5|
    t5 = Q[:, 4] * P.sign_corrections[4] - P.offsets[4]
    away = np.abs(np.sin(t5)) > 0.05
    assert away.mean() > 0.9
    d = np.abs((q - Q[:, None] + np.pi) % TWO_PI - np.pi).max(-1)
    d[~valid] = np.inf
    tol = 1e-8 + 100.0 * _file_rounding(name)  # [rad]
    assert (d.min(1)[away] < tol).all(), (name, d.min(1)[away].max(), tol)


@pytest.mark.parametrize("name", NAMES)
def test_robot_yaml_carries_the_rosi_values(name):
    data = yaml.safe_load((ROOT / "robots" / name / "robot.yaml").read_text())
    assert data["name"] == name
    assert data["units"] == {"length": "m", "angle": "rad", "time": "s"}
    rev = _revolute(name)
    joints = data["joints"]
    assert joints["names"] == [j["name"] for j in rev]
    for key in ("lower", "upper", "velocity", "effort"):
        assert np.allclose(joints[key], [j[key] for j in rev], rtol=0, atol=1e-12), key
    for key in ("acceleration", "jerk"):
        assert len(joints[key]) == 6 and min(joints[key]) > 0
    kin = data["kinematics"]
    assert kin["type"] == "opw"
    o = CHAINS[name]["opw"]
    for key in ("a1", "a2", "b", "c1", "c2", "c3", "c4"):
        assert kin[key] == o[key], key
    assert np.allclose(kin["offsets"], o["offsets"], rtol=0, atol=1e-10)
    assert [int(s) for s in kin["sign_corrections"]] == o["sign_corrections"]
    links = ["base_link"] + [j["child"] for j in rev]
    assert data["links"] == links
    assert set(data["masses"]) == set(links)
    assert set(data["collision"]) <= set(links)
    for a, b in data["disabled_collision_pairs"]:
        assert a in links and b in links
    assert data["controller_rate"] > 0


@pytest.mark.parametrize("name", NAMES)
def test_home_parks_torch_down_in_front(name):
    data = yaml.safe_load((ROOT / "robots" / name / "robot.yaml").read_text())
    lo, hi = _limits(name)
    home = np.asarray(data["home"], dtype=float)
    assert ((home > lo) & (home < hi)).all()
    T = _chain_fk(CHAINS[name]["joints"], home)  # the ROS-I chain, not the code under test
    assert T[2, 2] < -0.99  # tool0 z points down
    assert T[0, 3] > 0.2 and abs(T[1, 3]) < 0.05  # in front of the robot (+x), on its centre plane
    assert T[2, 3] > 0.15  # above the table (z = 0, the base plane)


def _our_link_origins(name: str) -> dict[str, np.ndarray]:
    """Link-frame origins at q = 0 of the seamplan convention, read off the ROS-I chain.

    base_link and link_1 at the base origin, link_2 / link_3 at the joint-2 / joint-3 centres (the ROS-I
    link_2 / link_3 origins for these arms), link_4..link_6 at the wrist centre (the ROS-I link_5 origin).
    """
    frames = _chain_frames(name, np.zeros(6))
    links = ["base_link"] + [j["child"] for j in _revolute(name)]
    wrist = frames[links[5]][:3, 3]
    joint2, joint3 = frames[links[2]][:3, 3], frames[links[3]][:3, 3]
    origins = [np.zeros(3), np.zeros(3), joint2, joint3, wrist, wrist, wrist]
    return dict(zip(links, origins, strict=True))


def _chain_frames(name: str, q) -> dict[str, np.ndarray]:
    """Every ROS-I link frame in base_link (the chain FK above, keeping the intermediate frames)."""
    out = {"base_link": np.eye(4)}
    T = np.eye(4)
    i = 0
    for j in CHAINS[name]["joints"]:
        J = np.eye(4)
        J[:3, :3] = _rpy(*j["rpy"])
        J[:3, 3] = j["xyz"]
        T = T @ J
        if j["type"] == "revolute":
            R = np.eye(4)
            R[:3, :3] = _rot(j["axis"], q[i])
            T = T @ R
            i += 1
        out[j["child"]] = T
    return out


def _segment_distance(p0, p1, q0, q1, n: int = 400) -> float:
    """Distance between two segments (the second sampled at n points; exact to ~|q1 - q0| / n)."""
    d = p1 - p0
    Y = q0 + np.linspace(0.0, 1.0, n)[:, None] * (q1 - q0)
    s = np.clip((Y - p0) @ d / max(d @ d, 1e-18), 0.0, 1.0)
    return float(np.linalg.norm(Y - (p0 + s[:, None] * d), axis=1).min())


def _cylinder_distance(c0, c1, radius, q0, q1, n: int = 400) -> float:
    """Distance between a solid flat-ended cylinder (axis c0-c1) and a segment (sampled at n points)."""
    length = np.linalg.norm(c1 - c0)
    u = (c1 - c0) / length
    X = q0 + np.linspace(0.0, 1.0, n)[:, None] * (q1 - q0) - c0
    s = X @ u
    rho = np.linalg.norm(X - s[:, None] * u, axis=1)
    return float(np.hypot(np.maximum(0.0, np.maximum(-s, s - length)), np.maximum(0.0, rho - radius)).min())


@pytest.mark.parametrize("name", NAMES)
def test_home_is_free_of_self_collision(name):
    data = yaml.safe_load((ROOT / "robots" / name / "robot.yaml").read_text())
    frames = _chain_frames(name, data["home"])
    zero = _chain_frames(name, np.zeros(6))
    ours = _our_link_origins(name)
    prims = []
    for link, items in data["collision"].items():
        # our frame = ROS-I frame shifted by the (constant, aligned-frame) origin difference at q = 0
        T = frames[link]
        shift = ours[link] - zero[link][:3, 3]
        for c in items:
            p0 = T[:3, :3] @ (np.asarray(c["p0"]) + shift) + T[:3, 3]
            p1 = T[:3, :3] @ (np.asarray(c.get("p1", c["p0"])) + shift) + T[:3, 3]
            prims.append((link, c["type"], p0, p1, c["radius"]))
    disabled = {frozenset(p) for p in data["disabled_collision_pairs"]}
    checked = 0
    for a, b in ((a, b) for i, a in enumerate(prims) for b in prims[i + 1 :]):
        if a[0] == b[0] or frozenset((a[0], b[0])) in disabled:
            continue
        if a[1] == "cylinder":
            assert b[1] in ("capsule", "sphere")  # a sphere is a capsule of length 0
            gap = _cylinder_distance(a[2], a[3], a[4], b[2], b[3]) - b[4]
        else:
            assert a[1] in ("capsule", "sphere") and b[1] in ("capsule", "sphere")
            gap = _segment_distance(a[2], a[3], b[2], b[3]) - a[4] - b[4]
        assert gap > 0.01, (name, a[0], b[0], gap)
        checked += 1
    assert checked >= 8


@pytest.mark.parametrize("name", NAMES)
def test_wrist_capsules_stop_at_the_flange(name):
    # the torch mounts on tool0: nothing of link_6 (nor of link_5, in which the flange normal is fixed too)
    # may reach past the flange plane
    data = yaml.safe_load((ROOT / "robots" / name / "robot.yaml").read_text())
    ours = _our_link_origins(name)
    T0 = _chain_fk(CHAINS[name]["joints"], np.zeros(6))
    for link in data["links"][-2:]:
        # tool0 z and tool0 position in the (aligned) link frame
        normal, flange = T0[:3, 2], T0[:3, 3] - ours[link]
        for c in data["collision"][link]:
            for p in (c["p0"], c.get("p1", c["p0"])):
                assert (np.asarray(p) - flange) @ normal + c["radius"] <= 1e-9, (name, link)
