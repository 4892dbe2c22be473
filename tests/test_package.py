"""Package surface: public names resolve, bundled data is found, transforms agree with scipy, CLI starts."""

import importlib
import subprocess
import sys

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import pipeline
from pipeline import resources
from pipeline.geometry import transforms

MODULES = [
    "pipeline",
    "pipeline.errors",
    "pipeline.resources",
    "pipeline.geometry.transforms",
    "pipeline.geometry.shapes",
    "pipeline.robot.ik",
    "pipeline.robot.model",
    "pipeline.robot.collision",
    "pipeline.cell.spec",
    "pipeline.cell.workpiece",
    "pipeline.seams.extract",
    "pipeline.geometry.spline",
    "pipeline.planning.candidates",
    "pipeline.planning.states",
    "pipeline.planning.tntp",
    "pipeline.app.planner",
    "pipeline.motion.bridge",
    "pipeline.motion.plan",
    "pipeline.motion.timing",
    "pipeline.motion.trajectory",
    "pipeline.io.mcap",
    "pipeline.io.atomic",
    "pipeline.app.verify",
    "pipeline.app.job",
    "pipeline.app.batch",
    "pipeline.app.compare",
    "pipeline.app.report",
    "pipeline.robot.urdf",
]


@pytest.mark.parametrize("name", MODULES)
def test_all_names_resolve(name):
    mod = importlib.import_module(name)
    for attr in getattr(mod, "__all__", []):
        assert hasattr(mod, attr), f"{name}.__all__ lists missing {attr}"


def test_bundled_data_found():
    assert "ur5" in resources.list_robots()
    assert {"flange", "torch22"} <= set(resources.list_tools())
    assert resources.default_spec().is_file()


def test_errors_share_one_root_with_distinct_exit_codes():
    errs = [
        pipeline.SpecError,
        pipeline.MeshError,
        pipeline.RobotModelError,
        pipeline.PlanningError,
        pipeline.ExportError,
    ]
    assert all(issubclass(e, pipeline.SeamplanError) for e in errs)
    assert pipeline.PlanningError.exit_code != pipeline.SpecError.exit_code


def test_rpy_matches_scipy_extrinsic_xyz():
    rng = np.random.default_rng(1)
    for rpy in rng.uniform(-3, 3, size=(200, 3)):
        R = transforms.rpy_to_matrix(rpy)
        np.testing.assert_allclose(R, Rotation.from_euler("xyz", rpy).as_matrix(), atol=1e-12)
        np.testing.assert_allclose(transforms.rpy_to_matrix(transforms.matrix_to_rpy(R)), R, atol=1e-9)


def test_inv_T_and_rotation_angle():
    rng = np.random.default_rng(2)
    Rs = Rotation.random(50, random_state=3)
    T = np.repeat(np.eye(4)[None], 50, 0)
    T[:, :3, :3] = Rs.as_matrix()
    T[:, :3, 3] = rng.normal(size=(50, 3))
    np.testing.assert_allclose(transforms.inv_T(T) @ T, np.repeat(np.eye(4)[None], 50, 0), atol=1e-12)
    ang = transforms.rotation_angle(np.eye(3)[None].repeat(50, 0), Rs.as_matrix())
    np.testing.assert_allclose(ang, Rs.magnitude(), atol=1e-9)
    assert transforms.rotation_angle(np.eye(3), transforms.rot_x(1e-7)) == pytest.approx(1e-7, rel=1e-6)


def test_cli_help_and_version_subprocess():
    out = subprocess.run([sys.executable, "-m", "pipeline", "--help"], capture_output=True, text=True)
    assert out.returncode == 0 and "plan" in out.stdout
    out = subprocess.run([sys.executable, "-m", "pipeline", "--version"], capture_output=True, text=True)
    assert out.returncode == 0 and out.stdout.startswith("seamplan ")
