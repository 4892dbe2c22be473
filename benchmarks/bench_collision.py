"""Collision and kinematics speed: median microseconds per configuration.

Scenario (the planner's typical cell): UR5 + torch22 vs a floor halfspace, 3 primitives (box, sphere,
cylinder) and a 20,480-triangle mesh (icosphere, subdivisions 5) next to the robot, plus all self pairs.
Batches of 10,000 configurations: uniform random inside the joint limits (mostly colliding, the
early exit helps), and the collision-free subset (worst case: every pair is evaluated).

Run: ``python benchmarks/bench_collision.py``
"""

from __future__ import annotations

import time

import numpy as np
import pinocchio as pin
import placo
import trimesh

from pipeline.geometry.shapes import Shape
from pipeline.geometry.transforms import make_T
from pipeline.robot.collision import CollisionWorld
from pipeline.robot.description import load_tool
from pipeline.robot.model import load_robot

REPS = 5
N = 10_000


def median_us(fn, n: int, reps: int = REPS) -> float:
    ts = []
    for _ in range(reps):
        t0 = time.perf_counter()
        fn()
        ts.append((time.perf_counter() - t0) / n * 1e6)
    return float(np.median(ts))


def main() -> None:
    robot = load_robot("ur5")
    torch = load_tool("torch22")
    ico = trimesh.creation.icosphere(subdivisions=5, radius=0.15)
    shapes = [
        Shape("floor", "halfspace"),
        Shape("box", "box", make_T(p=[0.45, 0.35, 0.1]), size=(0.2, 0.2, 0.2)),
        Shape("ball", "sphere", make_T(p=[0.4, -0.4, 0.3]), radius=0.08),
        Shape("post", "cylinder", make_T(p=[-0.5, 0.0, 0.3]), radius=0.05, length=0.6),
        Shape("part", "mesh", make_T(p=[0.55, 0.0, 0.15]), vertices=ico.vertices, faces=ico.faces),
    ]
    t0 = time.perf_counter()
    world = CollisionWorld(robot, torch, shapes)
    t_build = time.perf_counter() - t0
    rng = np.random.default_rng(0)
    Q = np.ascontiguousarray(rng.uniform(robot.lower, robot.upper, (N, 6)))
    coll = world.check(Q)
    free = Q[~coll]
    Qf = np.ascontiguousarray(np.resize(free, (N, 6)))  # repeat the free ones up to N

    print(
        f"scenario: {robot.name} + {torch.name}; floor, box, sphere, cylinder, "
        f"mesh {len(ico.faces)} triangles"
    )
    print(
        f"  world build {t_build * 1e3:.1f} ms; {world.n_pairs} pairs checked ({world.n_culled_pairs} culled)"
    )
    print(f"  random batch: {coll.mean() * 100:.1f} % colliding")
    print(f"  check(Q)     random : {median_us(lambda: world.check(Q), N):7.2f} us/config")
    print(f"  check(Q)     free   : {median_us(lambda: world.check(Qf), N):7.2f} us/config")
    print(f"  classify(Q)  random : {median_us(lambda: world.classify(Q), N):7.2f} us/config")
    print(f"  classify(Q)  free   : {median_us(lambda: world.classify(Qf), N):7.2f} us/config")

    # ordered pair list without broadphase (what classify uses after the broadphase said "collides")
    m, d, gm, gd = world._model, world._data, world._gm, world._gd

    def pairwise(QQ):
        for q in QQ:
            pin.computeCollisions(m, d, gm, gd, q, True)

    print(f"  pairwise, no broadphase, random : {median_us(lambda: pairwise(Q), N):7.2f} us/config")
    print(f"  pairwise, no broadphase, free   : {median_us(lambda: pairwise(Qf), N):7.2f} us/config")

    floor_only = CollisionWorld(robot, torch, shapes[:1])
    print(f"  floor + self only, random : {median_us(lambda: floor_only.check(Q), N):7.2f} us/config")

    # ---- kinematics --------------------------------------------------------------------------
    n = 5000
    Qk = Q[:n]
    print("kinematics (UR5):")

    def row(label: str, fn, count: int, unit: str = "us") -> None:
        print(f"  {label:34s}: {median_us(fn, count):7.3f} {unit}")

    row("fk_tool0(q)           pinocchio", lambda: [robot.fk_tool0(q) for q in Qk], n)
    row("jacobian(q)           pinocchio", lambda: [robot.jacobian(q) for q in Qk], n)
    row("manipulability(q)     pinocchio", lambda: [robot.manipulability(q) for q in Qk], n)
    pw = placo.RobotWrapper(str(robot.urdf_path), placo.Flags.ignore_collisions)
    off = pw.get_joint_offset("shoulder_pan_joint")

    def placo_fk():
        for q in Qk:
            pw.state.q[off : off + 6] = q
            pw.update_kinematics()
            pw.get_T_world_frame("tool0")

    def placo_jac():
        for _ in Qk:
            pw.frame_jacobian("tool0", "local_world_aligned")

    row("placo FK (set q, update, get T)", placo_fk, n)
    row("placo frame_jacobian (no update)", placo_jac, n)
    row("fk_tool0_batch(Q)     dh (numpy)", lambda: robot.fk_tool0_batch(Q), N, "us/config")
    row(
        "fk_tool0_batch(Q)     pinocchio",
        lambda: robot.fk_tool0_batch(Qk, method="pinocchio"),
        n,
        "us/config",
    )
    row("jacobian_batch(Q)     dh (numpy)", lambda: robot.jacobian_batch(Q), N, "us/config")
    row("manipulability_batch  dh (numpy)", lambda: robot.manipulability_batch(Q), N, "us/config")


if __name__ == "__main__":
    main()
