"""pipeline.geometry.spline against scipy (the oracle it replaces at run time)."""

import numpy as np
import pytest
from scipy.interpolate import CubicSpline as SciCubic
from scipy.interpolate import PchipInterpolator as SciPchip
from scipy.interpolate import make_interp_spline
from scipy.spatial.transform import Rotation
from scipy.spatial.transform import Slerp as SciSlerp

from pipeline.geometry.quaternions import matrix_from_quat, quat_from_matrix
from pipeline.geometry.spline import CubicSpline, PchipInterpolator, Slerp, linear_spline


def knots(rng, n):
    return np.cumsum(rng.uniform(0.1, 2.0, n))


@pytest.mark.parametrize("n", [2, 3, 4, 5, 9, 60])
@pytest.mark.parametrize("dims", [(), (3,), (6,)])
def test_not_a_knot_matches_scipy(n, dims):
    rng = np.random.default_rng(n)
    x = knots(rng, n)
    y = rng.normal(size=(n, *dims))
    ours, ref = CubicSpline(x, y), SciCubic(x, y, bc_type="not-a-knot")
    xq = np.linspace(x[0] - 0.5, x[-1] + 0.5, 301)
    for nu in range(4):
        np.testing.assert_allclose(ours(xq, nu), ref(xq, nu), rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(ours.c, ref.c, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("n", [3, 4, 5, 8, 100])
def test_periodic_matches_scipy_including_wrap(n):
    rng = np.random.default_rng(100 + n)
    x = knots(rng, n)
    y = rng.normal(size=(n, 3))
    y[-1] = y[0]
    ours, ref = CubicSpline(x, y, bc_type="periodic"), SciCubic(x, y, bc_type="periodic")
    xq = np.linspace(x[0] - 3.0, x[-1] + 3.0, 401)
    for nu in range(3):
        np.testing.assert_allclose(ours(xq, nu), ref(xq, nu), rtol=1e-9, atol=1e-9)


def test_pchip_and_linear_match_scipy():
    rng = np.random.default_rng(7)
    for n in (2, 3, 10, 50):
        x = knots(rng, n)
        y = np.cumsum(rng.uniform(-1, 2, n))  # not monotone everywhere: exercises the sign tests
        xq = np.linspace(x[0] - 0.3, x[-1] + 0.3, 257)
        np.testing.assert_allclose(PchipInterpolator(x, y)(xq), SciPchip(x, y)(xq), rtol=1e-10, atol=1e-10)
        Y = rng.normal(size=(n, 3))
        ref = make_interp_spline(x, Y, k=1)
        for nu in (0, 1):
            inner = xq[(xq > x[0]) & (xq < x[-1])]
            np.testing.assert_allclose(linear_spline(x, Y)(inner, nu), ref(inner, nu), rtol=1e-10, atol=1e-10)


def test_quaternions_round_trip_and_slerp_matches_scipy():
    R = Rotation.random(400, random_state=3)
    M = R.as_matrix()
    np.testing.assert_allclose(matrix_from_quat(quat_from_matrix(M)), M, atol=1e-12)
    q = quat_from_matrix(M)
    ref = R.as_quat()
    np.testing.assert_allclose(np.abs(np.sum(q * ref, axis=1)), 1.0, atol=1e-12)  # same up to sign
    rng = np.random.default_rng(5)
    t = knots(rng, 12)
    keys = Rotation.from_rotvec(np.cumsum(rng.normal(0, 0.8, (12, 3)), axis=0))
    tq = np.linspace(t[0], t[-1], 500)
    np.testing.assert_allclose(Slerp(t, keys.as_matrix())(tq), SciSlerp(t, keys)(tq).as_matrix(), atol=1e-9)
