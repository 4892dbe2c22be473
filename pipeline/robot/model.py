"""The loaded robot: a validated ``robot.yaml`` plus its pinocchio model; FK, Jacobian, manipulability.

The YAML is the source of truth: :func:`load_robot` regenerates the URDF text in memory
(:mod:`pipeline.robot.urdf`) and refuses a checked-in ``robots/<name>/<name>.urdf`` that differs from it
(stale file).

Kinematics: single-configuration FK and Jacobians use pinocchio directly on the generated URDF
(placo's ``RobotWrapper`` wraps the same pinocchio model but adds a floating base and a
state/update_kinematics round trip per query, measured 2-3x slower from Python; see
``benchmarks/bench_collision.py``). Batches use a vectorised numpy product of the joint origins
(:mod:`pipeline.robot.chain`, ``method="chain"``, the default for batches; the calibrated origins when
the robot file has a calibration; for the ``opw`` and ``numeric`` families the z-axis chain of the URDF
joints with its fixed tail, :func:`pipeline.robot.kinematics.z_chain`) or loop over pinocchio
(``method="pinocchio"``); both agree to 1e-12. IK (:meth:`Robot.ik_branches`) depends on the robot
file's family (:mod:`pipeline.robot.kinematics`): ``ur`` is the closed form on the nominal DH, refined
by Newton steps on the calibrated chain when there is a calibration; ``opw`` the OPW closed form
(:mod:`pipeline.robot.opw`); ``numeric`` multi-start + tracking (:mod:`pipeline.robot.numeric`). All
three give (N, 8, 6) solutions and (N, 8) validity; candidates, states and the DP do not know which.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from pipeline.errors import RobotModelError
from pipeline.geometry.transforms import inv_T
from pipeline.robot.chain import chain_fk, chain_fk_jacobian, refine_ik
from pipeline.robot.description import RobotSpec, Tool, read_robot_spec, resolve_model_file
from pipeline.robot.ik import ik_branches, wrap_to_pi
from pipeline.robot.numeric import NumericIk
from pipeline.robot.opw import opw_ik
from pipeline.robot.urdf import urdf_from_spec


def _as_Q(Q: Any) -> tuple[np.ndarray, bool]:
    Qa = np.ascontiguousarray(Q, dtype=float)
    if Qa.shape == (6,):
        return Qa[None], True
    if Qa.ndim != 2 or Qa.shape[1] != 6:
        raise ValueError(
            f"pipeline.robot.model: joint configurations must have shape (M, 6) or (6,), got {Qa.shape}"
        )
    return Qa, False


def _skew(r: np.ndarray) -> np.ndarray:
    x, y, z = r[..., 0], r[..., 1], r[..., 2]
    o = np.zeros_like(x)
    return np.stack([np.stack([o, -z, y], -1), np.stack([z, o, -x], -1), np.stack([-y, x, o], -1)], -2)


@dataclass(frozen=True, eq=False)
class Robot(RobotSpec):
    """A loaded robot: the validated ``robot.yaml`` plus its kinematic model (pinocchio).

    All poses are expressed in ``base_link`` (= world) unless a method is asked for ``base``.
    The internal pinocchio ``Data`` is a scratch buffer: one ``Robot`` must not be used from
    several threads at once (processes are fine: a ``Robot`` pickles as its ``robot.yaml`` path).

    Attributes:
        urdf_path: the checked-in URDF next to ``robot.yaml`` (None if there is none; the model is
            then built from the URDF generated in memory).
    """

    urdf_path: Path | None = None
    _urdf_text: str = field(default="", repr=False)
    _model: Any = field(default=None, repr=False)
    _data: Any = field(default=None, repr=False)
    _fid: Mapping[str, int] = field(default_factory=dict, repr=False)
    _links: frozenset[str] = field(default=frozenset(), repr=False)
    _tool0: int = field(default=-1, repr=False)
    _identity_tail: bool = field(default=True, repr=False)
    _numeric: Any = field(default=None, repr=False)

    def __reduce__(self):
        return (load_robot, (str(self.path),))

    # ---- model access ------------------------------------------------------------------------
    @property
    def urdf(self) -> str:
        """URDF text of the robot (identical to the checked-in file when there is one)."""
        return self._urdf_text

    @property
    def model(self) -> Any:
        """The pinocchio ``Model`` (fixed base at ``base_link``, nq = 6)."""
        return self._model

    def frame_id(self, frame: str) -> int:
        """Pinocchio frame index of a URDF link/frame name (``tool0``, ``wrist_3_link``, ...)."""
        try:
            return self._fid[frame]
        except KeyError:
            raise RobotModelError(
                f"{self.path}: unknown frame '{frame}'; valid: {', '.join(sorted(self._fid))}"
            ) from None

    # ---- FK ----------------------------------------------------------------------------------
    def _frame_pose(self, q: Any, fid: int) -> np.ndarray:
        qa = np.asarray(q, dtype=float)
        if qa.shape != (6,):
            raise ValueError(
                f"pipeline.robot.model: q must have shape (6,), got {qa.shape}; use the *_batch methods"
            )
        pin.forwardKinematics(self._model, self._data, qa)
        return pin.updateFramePlacement(self._model, self._data, fid).homogeneous

    def _ref(self, T: np.ndarray, frame: str) -> np.ndarray:
        if frame == "base_link":
            return T
        if frame == "base":
            return inv_T(self.T_base_link_base) @ T
        raise ValueError(
            f"pipeline.robot.model: reference frame must be 'base_link' or 'base', got {frame!r}"
        )

    def fk(self, q: Any, link: str = "tool0", *, ref: str = "base_link") -> np.ndarray:
        """Pose (4, 4) of any URDF frame for one configuration.

        Args:
            q: joint angles (6,) [rad].
            link: URDF frame name (default ``tool0``).
            ref: ``"base_link"`` (world) or ``"base"`` (DH/IK frame).
        """
        T = self._frame_pose(q, self.frame_id(link))
        return T if ref == "base_link" else self._ref(T, ref)

    def fk_tool0(self, q: Any, *, ref: str = "base_link") -> np.ndarray:
        """``T_ref_tool0`` (4, 4) for q (6,) [rad]."""
        T = self._frame_pose(q, self._tool0)
        return T if ref == "base_link" else self._ref(T, ref)

    def fk_tcp(self, q: Any, tool: Tool, *, ref: str = "base_link") -> np.ndarray:
        """``T_ref_tcp`` (4, 4) = ``T_ref_tool0 @ tool.T_tool0_tcp`` for q (6,) [rad]."""
        return self.fk_tool0(q, ref=ref) @ tool.T_tool0_tcp

    def fk_batch(self, Q: Any, link: str = "tool0", *, ref: str = "base_link") -> np.ndarray:
        """Poses (M, 4, 4) of a URDF frame for Q (M, 6) [rad] (a loop over pinocchio calls)."""
        Qa, _ = _as_Q(Q)
        fid = self.frame_id(link)
        out = np.empty((Qa.shape[0], 4, 4))
        m, dat = self._model, self._data
        for i in range(Qa.shape[0]):  # pinocchio has no batch FK; each call is ~1 us
            pin.forwardKinematics(m, dat, Qa[i])
            out[i] = pin.updateFramePlacement(m, dat, fid).homogeneous
        return self._ref(out, ref)

    def fk_tool0_batch(self, Q: Any, *, ref: str = "base_link", method: str = "chain") -> np.ndarray:
        """``Ts_ref_tool0`` (M, 4, 4) for Q (M, 6) [rad].

        Args:
            Q: joint angles (M, 6) [rad].
            ref: ``"base_link"`` (world) or ``"base"``.
            method: ``"chain"`` (vectorised numpy product of the joint origins, calibrated if the robot
                file has a calibration, :func:`pipeline.robot.chain.chain_fk`; ``"dh"`` is an alias
                kept for callers) or ``"pinocchio"`` (a loop over the URDF model).
        """
        Qa, _ = _as_Q(Q)
        if method in ("chain", "dh"):
            if ref not in ("base_link", "base"):
                raise ValueError(
                    f"pipeline.robot.model: reference frame must be 'base_link' or 'base', got {ref!r}"
                )
            T = chain_fk(self.joint_origins, Qa, self.T_base_link_base if ref == "base_link" else None)
            return T if self._identity_tail else T @ self.T_chain_tool0
        if method == "pinocchio":
            return self.fk_batch(Qa, "tool0", ref=ref)
        raise ValueError(f"pipeline.robot.model: method must be 'chain' or 'pinocchio', got {method!r}")

    def fk_tcp_batch(
        self, Q: Any, tool: Tool, *, ref: str = "base_link", method: str = "chain"
    ) -> np.ndarray:
        """``Ts_ref_tcp`` (M, 4, 4) for Q (M, 6) [rad]."""
        return self.fk_tool0_batch(Q, ref=ref, method=method) @ tool.T_tool0_tcp

    def link_poses(self, q: Any) -> dict[str, np.ndarray]:
        """Poses (4, 4) in ``base_link`` of every URDF link (for /tf export), q (6,) [rad]."""
        Qa, single = _as_Q(q)
        if not single:
            raise ValueError("pipeline.robot.model: link_poses() takes one configuration (6,)")
        pin.framesForwardKinematics(self._model, self._data, Qa[0])
        return {nm: self._data.oMf[i].homogeneous.copy() for nm, i in self._fid.items() if nm in self._links}

    # ---- Jacobians ---------------------------------------------------------------------------
    def jacobian(self, q: Any, tool: Tool | None = None) -> np.ndarray:
        """Geometric Jacobian (6, 6) of ``tool0`` (or of the TCP if ``tool`` is given).

        Rows are [v (3) [m/s]; omega (3) [rad/s]] of the frame origin, expressed in axes aligned with
        ``base_link`` (pinocchio ``LOCAL_WORLD_ALIGNED``); columns are the joints [per rad/s].
        """
        qa = np.asarray(q, dtype=float)
        if qa.shape != (6,):
            raise ValueError(
                f"pipeline.robot.model: jacobian() takes q (6,), got {qa.shape}; use jacobian_batch()"
            )
        fid = self._tool0
        J = pin.computeFrameJacobian(self._model, self._data, qa, fid, pin.LOCAL_WORLD_ALIGNED)
        if tool is not None:
            R = pin.updateFramePlacement(self._model, self._data, fid).rotation
            r = R @ tool.T_tool0_tcp[:3, 3]  # tool0 -> tcp in world axes
            J = J.copy()
            J[:3] -= _skew(r) @ J[3:]
        return J

    def jacobian_batch(self, Q: Any, tool: Tool | None = None) -> np.ndarray:
        """Geometric Jacobians (M, 6, 6) like :meth:`jacobian`, vectorised (the joint-origin chain)."""
        Qa, _ = _as_Q(Q)
        p = None if tool is None else tool.T_tool0_tcp[:3, 3]
        if not self._identity_tail:  # the point in the last joint frame
            tail = self.T_chain_tool0
            p = tail[:3, 3] + (tail[:3, :3] @ p if p is not None else 0.0)
        return chain_fk_jacobian(self.joint_origins, Qa, self.T_base_link_base, p)[1]

    # ---- IK ----------------------------------------------------------------------------------
    def ik_branches(
        self,
        Ts_base_tool0: Any,
        *,
        wrist_tol: float = 1e-9,
        reach_tol: float = 1e-9,
        q6_ref: float | np.ndarray = 0.0,
        return_dropped: bool = False,
    ) -> tuple[np.ndarray, np.ndarray] | tuple[np.ndarray, np.ndarray, int]:
        """All 8 IK branches for N ``tool0`` poses in ``base``, on this robot's (calibrated) kinematics.

        Without a calibration this is exactly :func:`pipeline.robot.ik.ik_branches` on the DH (same
        bits). With one, every valid closed-form solution of the nominal DH is refined by damped
        Gauss-Newton on the calibrated chain (:func:`pipeline.robot.chain.refine_ik`): FK of the result
        matches the target within :data:`~pipeline.robot.chain.REFINE_TOL` (m and rad); solutions that
        do not converge (next to singularities, where a nominal branch may have no calibrated
        counterpart), that move more than :data:`~pipeline.robot.chain.REFINE_MAX_MOVE` or that land
        on another branch's solution become invalid (q = 0) and are counted. Vectorised, NaN-free;
        the 2 pi twins are the caller's (:func:`pipeline.robot.ik.expand_shifts`), as before.

        Args:
            Ts_base_tool0: target poses (N, 4, 4) or (4, 4) [m].
            wrist_tol: see :func:`pipeline.robot.ik.ik_branches` [-].
            reach_tol: see :func:`pipeline.robot.ik.ik_branches` [-].
            q6_ref: see :func:`pipeline.robot.ik.ik_branches` [rad].
            return_dropped: also return the number of closed-form solutions the refinement dropped.

        Returns:
            ``q`` (N, 8, 6) [rad] and ``valid`` (N, 8) (for a (4, 4) input (8, 6) and (8,)), and the
            dropped count if asked.
        """
        if self.family != "ur":
            q, valid = self._ik_other(Ts_base_tool0)
            return (q, valid, 0) if return_dropped else (q, valid)
        kw = {"wrist_tol": wrist_tol, "reach_tol": reach_tol, "q6_ref": q6_ref}
        q, valid = ik_branches(self.dh, Ts_base_tool0, **kw)
        dropped = 0
        if self.calibration is not None and valid.any():
            T = np.asarray(Ts_base_tool0, dtype=float)
            Tb = np.broadcast_to(T[..., None, :, :], (*valid.shape, 4, 4))
            qr, ok = refine_ik(self.joint_origins, q[valid], Tb[valid])
            q0, valid0 = q, valid
            q = q.copy()
            q[valid0] = qr
            valid = valid0.copy()
            valid[valid0] = ok
            valid &= ~_converged_onto_another(q, q0, valid)
            q[~valid] = 0.0
            dropped = int(valid0.sum() - valid.sum())
        return (q, valid, dropped) if return_dropped else (q, valid)

    def _ik_other(self, Ts_base_tool0: Any) -> tuple[np.ndarray, np.ndarray]:
        """IK of the ``opw`` (closed form) and ``numeric`` (multi-start + tracking) families."""
        T = np.asarray(Ts_base_tool0, dtype=float)
        if self.family == "opw":
            return opw_ik(self.opw, T)
        single = T.ndim == 2
        Tc = T.reshape(-1, 4, 4) @ inv_T(self.T_chain_tool0)
        q, valid = self._numeric.solve(Tc)
        return (q[0], valid[0]) if single else (q, valid)

    def manipulability(self, q: Any) -> float:
        """Yoshikawa manipulability sqrt(det(J J^T)) of the tool0 Jacobian for q (6,) [rad].

        For the square 6x6 Jacobian this equals |det J|; it does not depend on the tool (shifting the
        reference point multiplies J by a unit-determinant matrix) nor on the frame orientation.
        """
        return float(abs(np.linalg.det(self.jacobian(q))))

    def manipulability_batch(self, Q: Any) -> np.ndarray:
        """Manipulability (M,) for Q (M, 6) [rad], vectorised."""
        return np.abs(np.linalg.det(self.jacobian_batch(Q)))

    # ---- limits ------------------------------------------------------------------------------
    def within_limits(self, Q: Any, tol: float = 0.0) -> np.ndarray:
        """True where every joint of Q (M, 6) [rad] lies in [lower - tol, upper + tol] -> bool (M,)."""
        Qa, single = _as_Q(Q)
        ok = ((Qa >= self.lower - tol) & (Qa <= self.upper + tol)).all(axis=1)
        return ok[0] if single else ok


def _converged_onto_another(q: np.ndarray, q0: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """(..., 8) True for a refined solution that landed on another branch's (it moved further).

    Two refined branches of one pose within 1e-7 rad of each other whose closed-form starts were
    apart (> 1e-6 rad): the one that moved further is dropped. Branches that already coincided in
    the closed form (a singular pose) are left to the caller, as for the closed form alone.
    """
    out = np.zeros(valid.shape, dtype=bool)
    moved = np.abs(wrap_to_pi(q - q0)).max(axis=-1)
    for a in range(8):
        for b in range(a + 1, 8):
            same = (np.abs(wrap_to_pi(q[..., a, :] - q[..., b, :])).max(axis=-1) < 1e-7) & valid[..., a]
            same &= valid[..., b] & (np.abs(wrap_to_pi(q0[..., a, :] - q0[..., b, :])).max(axis=-1) > 1e-6)
            if same.any():
                drop_a = moved[..., a] > moved[..., b]
                out[..., a] |= same & drop_a
                out[..., b] |= same & ~drop_a
    return out


def _build_model(urdf_text: str, src: str) -> tuple[Any, Any, dict[str, int]]:
    try:
        model = pin.buildModelFromXML(urdf_text)
    except Exception as err:  # pinocchio raises plain RuntimeError/ValueError
        raise RobotModelError(f"{src}: URDF rejected by pinocchio ({err})") from None
    fids = {f.name: i for i, f in enumerate(model.frames) if f.name != "universe"}
    return model, model.createData(), fids


def load_robot(name_or_path: str | Path) -> Robot:
    """Load a robot by bundled name (``"ur5"``) or by the path of a ``robot.yaml`` (or its folder).

    Raises:
        RobotModelError: unknown name (the message lists the bundled robots), malformed YAML,
            or a checked-in URDF that differs from the one generated from the YAML.
    """
    path = resolve_model_file(name_or_path, "robot")
    spec = read_robot_spec(path)
    text = urdf_from_spec(spec)
    urdf_path: Path | None = spec.path.parent / f"{spec.name}.urdf"
    if urdf_path.is_file():
        if urdf_path.read_text() != text:
            raise RobotModelError(
                f"{urdf_path}: stale URDF, differs from {spec.path}; regenerate with "
                f"'python -m pipeline.robot.urdf --write {spec.path}'"
            )
    else:
        urdf_path = None
    return robot_from_spec(spec, urdf_path=urdf_path, urdf_text=text)


def robot_from_spec(spec: RobotSpec, *, urdf_path: Path | None = None, urdf_text: str | None = None) -> Robot:
    """A :class:`Robot` from a validated description (pinocchio model of its generated URDF).

    Args:
        spec: the description (e.g. :func:`~pipeline.robot.description.read_robot_spec` of a stored text).
        urdf_path: the checked-in URDF it matches, if any (informational).
        urdf_text: the URDF generated from ``spec`` if already at hand.
    """
    text = urdf_from_spec(spec) if urdf_text is None else urdf_text
    model, data, fids = _build_model(text, str(urdf_path or spec.path))
    links = frozenset(f.name for f in model.frames if f.type == pin.FrameType.BODY)
    kw = {f: getattr(spec, f) for f in RobotSpec.__dataclass_fields__}
    numeric = None
    if spec.family == "numeric":
        numeric = NumericIk(
            T_origins=spec.joint_origins, lower=spec.lower, upper=spec.upper, n_seeds=spec.numeric_seeds
        )
    return Robot(
        **kw,
        urdf_path=urdf_path,
        _urdf_text=text,
        _model=model,
        _data=data,
        _fid=fids,
        _links=links,
        _tool0=fids["tool0"],
        _identity_tail=bool(np.array_equal(spec.T_chain_tool0, np.eye(4))),
        _numeric=numeric,
    )


__all__: Sequence[str] = ("Robot", "load_robot", "robot_from_spec")
