"""Small numpy interpolants: cubic splines, PCHIP, linear pieces and rotation slerp.

Why not scipy: ``import scipy.interpolate`` (which pulls scipy.special/optimize/linalg) and
``import scipy.spatial.transform`` cost about 0.5 s and 0.4 s per process on this machine — most of
the start-up time of a ``seamplan plan`` run. These classes reproduce the scipy behaviour seamplan
uses (same formulas: slope-based not-a-knot and periodic cubic splines, Fritsch–Butland PCHIP
derivatives, shortest-arc slerp) and are tested against scipy in ``tests/test_spline.py``.

All interpolants take knots ``x`` (n,) strictly increasing and values ``y`` (n, ...) along axis 0;
``__call__(xq, nu=0)`` returns values (or the nu-th derivative) with shape ``xq.shape + y.shape[1:]``.
Piecewise polynomials keep scipy's coefficient layout: ``c`` (4, n-1, ...), highest power first, in
the local variable ``xq - x[i]``.
"""

from __future__ import annotations

import numpy as np

from pipeline.geometry.quaternions import matrix_from_quat, quat_from_matrix


class PPoly:
    """Piecewise cubic polynomial on breakpoints ``x`` (n,), coefficients ``c`` (4, n-1, ...).

    Outside [x0, x_{n-1}] it extrapolates the end pieces, or wraps around when ``periodic``.
    """

    def __init__(self, c: np.ndarray, x: np.ndarray, periodic: bool = False) -> None:
        self.c = np.asarray(c, dtype=float)
        self.x = np.asarray(x, dtype=float)
        self.periodic = periodic

    def __call__(self, xq, nu: int = 0) -> np.ndarray:
        """Value (nu = 0) or nu-th derivative (nu <= 3) at xq (any shape)."""
        xq = np.asarray(xq, dtype=float)
        flat = xq.ravel()
        if self.periodic:
            x0, x1 = self.x[0], self.x[-1]
            flat = x0 + np.mod(flat - x0, x1 - x0)
        i = np.clip(np.searchsorted(self.x, flat, side="right") - 1, 0, len(self.x) - 2)
        t = flat - self.x[i]
        c3, c2, c1, c0 = self.c[0][i], self.c[1][i], self.c[2][i], self.c[3][i]
        t = t.reshape(t.shape + (1,) * (c0.ndim - 1))
        if nu == 0:
            out = ((c3 * t + c2) * t + c1) * t + c0
        elif nu == 1:
            out = (3 * c3 * t + 2 * c2) * t + c1
        elif nu == 2:
            out = 6 * c3 * t + 2 * c2
        elif nu == 3:
            out = 6 * c3 + 0 * t
        else:
            out = np.zeros_like(c0 + 0 * t)
        return out.reshape(xq.shape + self.c.shape[2:])

    def derivative(self, nu: int = 1) -> _Derivative:
        """The nu-th derivative as a callable."""
        return _Derivative(self, nu)


class _Derivative:
    def __init__(self, p: PPoly, nu: int) -> None:
        self.p, self.nu = p, nu

    def __call__(self, xq, nu: int = 0) -> np.ndarray:
        return self.p(xq, self.nu + nu)


def _hermite(x: np.ndarray, y: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Coefficients (4, n-1, ...) of the cubic Hermite pieces through y with slopes s."""
    dx = np.diff(x).reshape((-1,) + (1,) * (y.ndim - 1))
    slope = np.diff(y, axis=0) / dx
    t = (s[:-1] + s[1:] - 2 * slope) / dx
    return np.stack([t / dx, (slope - s[:-1]) / dx - t, s[:-1], y[:-1]])


def _solve_tridiagonal(lower: np.ndarray, diag: np.ndarray, upper: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Thomas algorithm: lower[i] multiplies x[i-1] in row i (lower[0] unused), upper[i] x[i+1]."""
    n = len(diag)
    cp = np.zeros(n)
    dp = np.zeros_like(b)
    cp[0] = upper[0] / diag[0] if n > 1 else 0.0
    dp[0] = b[0] / diag[0]
    for i in range(1, n):
        m = diag[i] - lower[i] * cp[i - 1]
        if i < n - 1:
            cp[i] = upper[i] / m
        dp[i] = (b[i] - lower[i] * dp[i - 1]) / m
    out = np.zeros_like(b)
    out[-1] = dp[-1]
    for i in range(n - 2, -1, -1):
        out[i] = dp[i] - cp[i] * out[i + 1]
    return out


def _solve_cyclic(lower, diag, upper, b):
    """Cyclic tridiagonal solve (corners lower[0] at (0, n-1), upper[n-1] at (n-1, 0)): Sherman–Morrison."""
    n = len(diag)
    alpha, beta = upper[-1], lower[0]  # A[n-1, 0], A[0, n-1]
    gamma = -diag[0]
    d = diag.astype(float).copy()
    d[0] -= gamma
    d[-1] -= alpha * beta / gamma
    lo = lower.astype(float).copy()
    up = upper.astype(float).copy()
    lo[0] = 0.0
    up[-1] = 0.0
    x = _solve_tridiagonal(lo, d, up, b)
    u = np.zeros(n)
    u[0], u[-1] = gamma, alpha
    z = _solve_tridiagonal(lo, d, up, u)
    fact = (x[0] + beta * x[-1] / gamma) / (1.0 + z[0] + beta * z[-1] / gamma)
    return x - np.multiply.outer(z, fact) if x.ndim > 1 else x - fact * z


class CubicSpline(PPoly):
    """Interpolating C2 cubic spline (scipy ``CubicSpline`` semantics, axis 0 only).

    Args:
        x: knots (n,), strictly increasing.
        y: values (n, ...).
        bc_type: ``"not-a-knot"`` (default) or ``"periodic"`` (requires y[0] == y[-1]; evaluation wraps).
    """

    def __init__(self, x, y, bc_type: str = "not-a-knot", axis: int = 0) -> None:
        if axis != 0:
            raise ValueError("pipeline.geometry.spline.CubicSpline: only axis=0 is supported")
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        n = len(x)
        if n < 2 or y.shape[0] != n or not np.all(np.diff(x) > 0):
            raise ValueError(
                "pipeline.geometry.spline.CubicSpline: need n >= 2 strictly increasing knots, y of length n"
            )
        dxv = np.diff(x)
        dx = dxv.reshape((-1,) + (1,) * (y.ndim - 1))
        slope = np.diff(y, axis=0) / dx
        if bc_type == "periodic":
            if not np.allclose(y[0], y[-1], rtol=1e-12, atol=1e-12):
                raise ValueError("pipeline.geometry.spline.CubicSpline: periodic needs y[0] == y[-1]")
            m = n - 1
            prev = np.arange(m) - 1  # -1 wraps to the last interval
            lower, diag, upper = dxv, 2 * (dxv[prev] + dxv), dxv[prev]
            b = 3 * (dx * slope[prev] + dx[prev] * slope)
            if m < 3:  # tiny loops: the cyclic system written out densely
                A = np.zeros((m, m))
                for i in range(m):
                    A[i, prev[i] % m] += lower[i]
                    A[i, i] += diag[i]
                    A[i, (i + 1) % m] += upper[i]
                sol = np.linalg.solve(A, b.reshape(m, -1)).reshape(b.shape)
            else:
                sol = _solve_cyclic(lower, diag, upper, b)
            s = np.concatenate([sol, sol[:1]])
            super().__init__(_hermite(x, y, s), x, periodic=True)
            return
        if bc_type != "not-a-knot":
            raise ValueError(
                f"pipeline.geometry.spline.CubicSpline: bc_type {bc_type!r} (valid: not-a-knot, periodic)"
            )
        if n == 2:
            s = np.concatenate([slope, slope])
        elif n == 3:  # not-a-knot on 3 points: the parabola through them
            a = (slope[1] - slope[0]) / (x[2] - x[0])
            s = np.stack([slope[0] - a * dxv[0], slope[0] + a * dxv[0], slope[1] + a * dxv[1]])
        else:
            lower = np.zeros(n)
            diag = np.zeros(n)
            upper = np.zeros(n)
            b = np.zeros_like(y)
            lower[1:-1] = dxv[1:]
            diag[1:-1] = 2 * (dxv[:-1] + dxv[1:])
            upper[1:-1] = dxv[:-1]
            b[1:-1] = 3 * (dx[1:] * slope[:-1] + dx[:-1] * slope[1:])
            d0 = x[2] - x[0]
            diag[0], upper[0] = dxv[1], d0
            b[0] = ((dxv[0] + 2 * d0) * dxv[1] * slope[0] + dxv[0] ** 2 * slope[1]) / d0
            d1 = x[-1] - x[-3]
            diag[-1], lower[-1] = dxv[-2], d1
            b[-1] = (dxv[-1] ** 2 * slope[-2] + (2 * d1 + dxv[-1]) * dxv[-2] * slope[-1]) / d1
            s = _solve_tridiagonal(lower, diag, upper, b)
        super().__init__(_hermite(x, y, s), x)


def linear_spline(x, y) -> PPoly:
    """Piecewise-linear interpolant (scipy ``make_interp_spline(x, y, k=1)``)."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    dx = np.diff(x).reshape((-1,) + (1,) * (y.ndim - 1))
    slope = np.diff(y, axis=0) / dx
    z = np.zeros_like(slope)
    return PPoly(np.stack([z, z, slope, y[:-1]]), x)


class PchipInterpolator(PPoly):
    """Monotone piecewise-cubic Hermite interpolant of 1-D data (scipy ``PchipInterpolator``)."""

    def __init__(self, x, y) -> None:
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        h = np.diff(x)
        m = np.diff(y) / h
        if len(x) == 2:
            d = np.array([m[0], m[0]])
        else:
            d = np.zeros(len(x))
            sm = np.sign(m)
            cond = (sm[1:] != sm[:-1]) | (m[1:] == 0) | (m[:-1] == 0)
            w1 = 2 * h[1:] + h[:-1]
            w2 = h[1:] + 2 * h[:-1]
            with np.errstate(divide="ignore", invalid="ignore"):
                whmean = (w1 / m[:-1] + w2 / m[1:]) / (w1 + w2)
                d[1:-1] = np.where(cond, 0.0, 1.0 / whmean)
            d[0] = self._edge(h[0], h[1], m[0], m[1])
            d[-1] = self._edge(h[-1], h[-2], m[-1], m[-2])
        super().__init__(_hermite(x, y, d), x)

    @staticmethod
    def _edge(h0, h1, m0, m1) -> float:
        d = ((2 * h0 + h1) * m0 - h0 * m1) / (h0 + h1)
        if np.sign(d) != np.sign(m0):
            return 0.0
        if np.sign(m0) != np.sign(m1) and abs(d) > 3 * abs(m0):
            return 3 * m0
        return float(d)


class Slerp:
    """Shortest-arc spherical linear interpolation of key rotations (scipy ``Slerp`` semantics).

    Args:
        times: key times (n,), strictly increasing.
        R: key rotation matrices (n, 3, 3).
    """

    def __init__(self, times, R) -> None:
        self.t = np.asarray(times, dtype=float)
        q = quat_from_matrix(R)
        for i in range(1, len(q)):  # same hemisphere as the previous key: the shortest arc
            if np.dot(q[i - 1], q[i]) < 0:
                q[i] = -q[i]
        self.q = q

    def __call__(self, tq) -> np.ndarray:
        """Rotation matrices (K, 3, 3) at times tq (K,) inside [t0, t_{n-1}]."""
        tq = np.atleast_1d(np.asarray(tq, dtype=float))
        if np.any(tq < self.t[0] - 1e-12) or np.any(tq > self.t[-1] + 1e-12):
            raise ValueError("pipeline.geometry.spline.Slerp: time outside the key range")
        i = np.clip(np.searchsorted(self.t, tq, side="right") - 1, 0, len(self.t) - 2)
        a = np.clip((tq - self.t[i]) / (self.t[i + 1] - self.t[i]), 0.0, 1.0)
        q0, q1 = self.q[i], self.q[i + 1]
        cos = np.clip(np.sum(q0 * q1, axis=1), -1.0, 1.0)
        ang = np.arccos(cos)
        small = ang < 1e-9
        s = np.sin(ang)
        with np.errstate(invalid="ignore", divide="ignore"):
            w0 = np.where(small, 1 - a, np.sin((1 - a) * ang) / s)
            w1 = np.where(small, a, np.sin(a * ang) / s)
        return matrix_from_quat(w0[:, None] * q0 + w1[:, None] * q1)


__all__ = [
    "CubicSpline",
    "PPoly",
    "PchipInterpolator",
    "Slerp",
    "linear_spline",
]
