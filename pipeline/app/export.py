"""``seamplan export``: a planned MCAP as a URScript program, a ROS 2 FollowJointTrajectory goal and a CSV.

Everything is read through :func:`pipeline.io.mcap_read.read_mcap` (``published=True``): the samples
written are the file's ``/joint_states`` messages (positions, velocities: one message per trajectory
sample), which must match ``/joint_trajectory`` (the same stamps, within ``JS_TOL``); accelerations
and the segments come from the trajectory. The three writers are :mod:`pipeline.io.urscript`,
:mod:`pipeline.io.ros2_goal` and :mod:`pipeline.io.samples_csv`.

**URScript size decision.** One program, straight-line ``servoj`` calls (one per sample, no lists
beyond the 6 joint values), refused with a one-line error above ``max_servoj`` lines (default
:data:`MAX_SERVOJ` = 10,000: 80 s at 125 Hz, 20 s at 500 Hz). The URScript manual documents no
maximum program length and the controller parses a program whole before running it; rather than
split a continuous weld into programs (the controller stops between programs) or guess a limit we
cannot test here, the exporter refuses and says how to stream instead: the CSV at the controller rate
through RTDE (``ur_rtde``'s ``servoJ`` loop) or the ROS 2 goal through ur_robot_driver.
``--max-servoj`` raises the cap for a controller where a longer program was tried.

All outputs of one call are one output set (:func:`pipeline.io.atomic.output_set`): they appear
together or not at all; the bytes depend only on the MCAP's content and the options.
"""

from __future__ import annotations

import hashlib
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pipeline.errors import ExitCode, ExportError, SeamplanError
from pipeline.io.atomic import check_writable, output_set, write_atomic
from pipeline.io.mcap_read import LoadedPlan, read_mcap
from pipeline.io.ros2_goal import write_goal_yaml
from pipeline.io.samples_csv import write_samples_csv
from pipeline.io.urscript import (
    CONTROLLER_RATES,
    GAIN_RANGE,
    LOOKAHEAD_RANGE,
    STANDARD_DIGITAL_OUTPUTS,
    ServoSettings,
    is_identifier,
    program_name,
    write_urscript,
)

MAX_SERVOJ = 10_000  # default cap of servoj lines in one URScript program (see the module docstring)
JS_TOL = 1e-9  # [rad], [rad/s] /joint_states vs /joint_trajectory (the writer stores the same float64)
MAX_ARG_BYTES = 128 * 1024  # Linux MAX_ARG_STRLEN: the longest single command-line argument [bytes]
MOVEJ_SPEED_MAX = math.pi  # [rad/s] UR5/UR5e/UR10e joint speed limits are at most 180 deg/s
MOVEJ_ACC_MAX = 40.0  # [rad/s^2] a sanity bound (the controller's safety limits still apply)
SEND_GOAL = (
    "ros2 action send_goal /scaled_joint_trajectory_controller/follow_joint_trajectory "
    'control_msgs/action/FollowJointTrajectory "$(cat {goal})"'
)


class ExportUsageError(SeamplanError):
    """An export option is out of range, missing, or contradicts another (exit 2)."""

    exit_code = ExitCode.BAD_INPUT


@dataclass(frozen=True)
class ExportOptions:
    """What to write and how; checked on construction (one-line :class:`ExportUsageError`).

    Attributes:
        urscript: URScript program path, or None.
        ros2_goal: FollowJointTrajectory goal YAML path, or None.
        csv: samples CSV path, or None.
        lookahead: servoj lookahead_time [s], 0.03–0.2.
        gain: servoj gain, 100–2000.
        movej_speed: joint speed of the movej to the first sample [rad/s], (0, π].
        movej_acc: its joint acceleration (also the final stopj's) [rad/s²], (0, 40].
        arc_do: standard digital output 0–7 switched on at every track start, off at its end.
        arc_on: URScript function called at every track start (with ``arc_off``).
        arc_off: URScript function called at every track end (with ``arc_on``).
        max_servoj: most servoj lines the program may have (more: refused, stream instead).
        path_tolerance: goal's path_tolerance position per joint [rad] (0: controller default).
        goal_tolerance: goal's goal_tolerance position per joint [rad] (0: controller default).
        goal_velocity_tolerance: goal's goal_tolerance velocity per joint [rad/s] (0: default).
        goal_time_tolerance: goal's goal_time_tolerance [s].
    """

    urscript: Path | None = None
    ros2_goal: Path | None = None
    csv: Path | None = None
    lookahead: float = 0.1
    gain: float = 300.0
    movej_speed: float = 0.5
    movej_acc: float = 0.5
    arc_do: int | None = None
    arc_on: str | None = None
    arc_off: str | None = None
    max_servoj: int = MAX_SERVOJ
    path_tolerance: float = 0.05
    goal_tolerance: float = 0.01
    goal_velocity_tolerance: float = 0.01
    goal_time_tolerance: float = 0.5

    def __post_init__(self):
        if not self.outputs():
            raise ExportUsageError(
                "export: nothing to write; give at least one of --urscript, --ros2-goal, --csv"
            )

        def in_range(flag, v, lo, hi, unit, lo_open=False):
            ok = math.isfinite(v) and (lo < v if lo_open else lo <= v) and v <= hi
            if not ok:
                bracket = "(" if lo_open else "["
                raise ExportUsageError(
                    f"export: {flag} {v:g}: outside the valid range {bracket}{lo:g}, {hi:g}] {unit}"
                )

        in_range("--lookahead", self.lookahead, *LOOKAHEAD_RANGE, "s (servoj lookahead_time)")
        in_range("--gain", self.gain, *GAIN_RANGE, "(servoj gain)")
        in_range("--movej-speed", self.movej_speed, 0.0, MOVEJ_SPEED_MAX, "rad/s", lo_open=True)
        in_range("--movej-acc", self.movej_acc, 0.0, MOVEJ_ACC_MAX, "rad/s²", lo_open=True)
        for flag, v, unit in (
            ("--path-tolerance", self.path_tolerance, "rad; 0 = the controller's default"),
            ("--goal-tolerance", self.goal_tolerance, "rad; 0 = the controller's default"),
            (
                "--goal-velocity-tolerance",
                self.goal_velocity_tolerance,
                "rad/s; 0 = the controller's default",
            ),
            ("--goal-time-tolerance", self.goal_time_tolerance, "s"),
        ):
            if not (math.isfinite(v) and v >= 0):
                raise ExportUsageError(f"export: {flag} {v:g}: must be a finite number ≥ 0 ({unit})")
        if self.max_servoj < 1:
            raise ExportUsageError(f"export: --max-servoj {self.max_servoj}: must be at least 1")
        if self.arc_do is not None and self.arc_do not in STANDARD_DIGITAL_OUTPUTS:
            raise ExportUsageError(
                f"export: --arc-do {self.arc_do}: not a standard digital output (valid: 0 to 7)"
            )
        if (self.arc_on is None) != (self.arc_off is None):
            given, missing = ("--arc-on", "--arc-off") if self.arc_off is None else ("--arc-off", "--arc-on")
            raise ExportUsageError(
                f"export: {given} needs {missing} too (the functions that start and stop the arc)"
            )
        if self.arc_on is not None and self.arc_do is not None:
            raise ExportUsageError("export: --arc-do and --arc-on/--arc-off exclude each other; choose one")
        for flag, name in (("--arc-on", self.arc_on), ("--arc-off", self.arc_off)):
            if name is not None and not is_identifier(name):
                raise ExportUsageError(
                    f"export: {flag} {name!r}: not a URScript function name (letters, digits and _, not "
                    "starting with a digit, not a keyword)"
                )
        if self.arc_on is not None and self.arc_on == self.arc_off:
            raise ExportUsageError(
                f"export: --arc-on and --arc-off are both {self.arc_on!r}; give two functions"
            )
        if any(v is not None for v in (self.arc_do, self.arc_on)) and self.urscript is None:
            raise ExportUsageError(
                "export: --arc-do/--arc-on/--arc-off apply to --urscript only; give --urscript"
            )

    def outputs(self) -> list[tuple[str, Path]]:
        """(flag, path) of every requested output, in writing order."""
        out = [("--urscript", self.urscript), ("--ros2-goal", self.ros2_goal), ("--csv", self.csv)]
        return [(flag, Path(p)) for flag, p in out if p is not None]

    def servo(self) -> ServoSettings:
        """The URScript settings."""
        return ServoSettings(
            lookahead=self.lookahead,
            gain=self.gain,
            movej_speed=self.movej_speed,
            movej_acc=self.movej_acc,
            arc_do=self.arc_do,
            arc_on=self.arc_on,
            arc_off=self.arc_off,
        )


@dataclass(frozen=True)
class ExportResult:
    """What :func:`export_file` wrote.

    Attributes:
        written: the output files, in writing order.
        samples: number of trajectory samples exported.
        rate: sample rate [Hz].
        tracks: number of track segments (arc-on/arc-off pairs in the URScript).
        warnings: one-line notes for the user (e.g. a goal too long for one command-line argument).
    """

    written: tuple[Path, ...]
    samples: int
    rate: float
    tracks: int
    warnings: tuple[str, ...]


def _same(a: Path, b: Path) -> bool:
    try:
        return a.resolve() == b.resolve() or (a.exists() and b.exists() and os.path.samefile(a, b))
    except OSError:
        return False


def check_outputs(mcap: Path, options: ExportOptions) -> None:
    """Fail fast: outputs distinct from the input and from each other, their folders existing and writable."""
    outs = options.outputs()
    for i, (flag, p) in enumerate(outs):
        if _same(p, mcap):
            raise ExportUsageError(f"{p}: {flag} would overwrite the input {mcap}; choose another path")
        for flag2, p2 in outs[:i]:
            if _same(p, p2):
                raise ExportUsageError(f"{p}: given to both {flag2} and {flag}; choose two paths")
        check_writable(p)


@dataclass(frozen=True)
class _Samples:
    """The samples to export, checked against each other (K samples, 6 joints)."""

    names: tuple[str, ...]
    t: np.ndarray  # [s] (K,)
    time_ns: np.ndarray  # [ns] from the first sample (K,)
    q: np.ndarray  # [rad] (K, 6), /joint_states positions
    qd: np.ndarray  # [rad/s] (K, 6), /joint_states velocities
    qdd: np.ndarray  # [rad/s^2] (K, 6), /joint_trajectory accelerations


def _samples(mcap: Path, plan: LoadedPlan) -> _Samples:
    traj, pub = plan.trajectory, plan.published
    k = traj.q.shape[0]
    if k == 0:
        raise ExportError(f"{mcap}: /joint_trajectory has no samples")
    if pub is None or pub.js_position.shape[0] != k:
        n = 0 if pub is None else pub.js_position.shape[0]
        raise ExportError(
            f"{mcap}: /joint_states has {n} messages, expected one per trajectory sample ({k}); "
            "run `seamplan verify` on it"
        )
    if not np.array_equal(pub.js_ns, pub.sample_ns):
        raise ExportError(
            f"{mcap}: /joint_states stamps are not the trajectory's sample times; run `seamplan verify`"
        )
    for what, js, ref in (("position", pub.js_position, traj.q), ("velocity", pub.js_velocity, traj.qd)):
        if not np.all(np.isfinite(js)):
            raise ExportError(
                f"{mcap}: /joint_states {what} is missing a joint or not finite; run `seamplan verify`"
            )
        dev = float(np.max(np.abs(js - ref)))
        if dev > JS_TOL:
            raise ExportError(
                f"{mcap}: /joint_states {what} differs from /joint_trajectory by {dev:.3g} (> {JS_TOL:g}); "
                "run `seamplan verify`"
            )
    if not np.all(np.isfinite(traj.qdd)):
        raise ExportError(f"{mcap}: /joint_trajectory accelerations are not finite")
    time_ns = pub.sample_ns - pub.sample_ns[0]
    if np.any(np.diff(time_ns) <= 0):
        raise ExportError(f"{mcap}: sample times do not increase")
    return _Samples(traj.joint_names, traj.t, time_ns, pub.js_position, pub.js_velocity, traj.qdd)


def _tracks(plan: LoadedPlan) -> list[tuple[int, int, str]]:
    """(first sample, last sample, label) of every track: the samples at its t0 and at its t1."""
    traj = plan.trajectory
    last = traj.q.shape[0] - 1
    out = []
    for i, seg in enumerate(traj.segments):
        if seg.kind == "track":
            b = min(seg.k0, last)
            e = max(b, min(seg.k1, last))  # k1: the next segment's first sample = the one at t1
            out.append((b, e, f"segment {i}, seam {seg.seam}"))
    return out


def export_file(mcap: str | os.PathLike, options: ExportOptions) -> ExportResult:
    """Write the requested exports of ``mcap`` (one output set).

    Raises:
        ExportUsageError: an option does not fit the file (rate not a UR controller's, too many samples
            for one URScript program, an output equal to the input or to another output).
        ExportError: the input is not a readable seamplan MCAP, its topics disagree, or an output cannot
            be written (its folder missing or not writable); nothing is written then.
    """
    from pipeline import __version__

    mcap = Path(mcap)
    check_outputs(mcap, options)
    plan = read_mcap(mcap, published=True)
    traj = plan.trajectory
    smp = _samples(mcap, plan)
    k = smp.q.shape[0]
    rate = float(traj.rate)
    if options.urscript is not None:
        family = str(plan.summary.get("kinematics", "ur"))
        if family != "ur":
            raise ExportUsageError(
                f"{mcap}: planned for robot '{plan.metadata.get('robot', '?')}' ({family} kinematics); "
                "--urscript is for Universal Robots arms (valid: --ros2-goal or --csv for other controllers)"
            )
        if rate not in CONTROLLER_RATES:
            raise ExportUsageError(
                f"{mcap}: sampled at {rate:g} Hz; --urscript needs a rate a UR controller servos at "
                "(valid: 125 Hz CB3/e-series, 500 Hz e-series): re-plan with output.rate 125 or 500"
            )
        if k > options.max_servoj:
            raise ExportUsageError(
                f"{mcap}: {k} samples = {k} servoj lines, more than --max-servoj {options.max_servoj} "
                "for one URScript program (the Script Manual gives no maximum; long ones reportedly fail); "
                "stream it instead: --csv rows at the controller rate through RTDE (ur_rtde servoJ), or "
                "--ros2-goal through ur_robot_driver, or raise --max-servoj once tried on your controller"
            )
    tracks = _tracks(plan)
    name = str(plan.summary.get("name") or mcap.stem)
    digest = hashlib.sha256(mcap.read_bytes()).hexdigest()
    robot = f"{plan.metadata.get('robot', '?')} + {plan.metadata.get('tool', '?')}"
    source = f"seamplan {__version__} export of plan {name!r} ({robot}); source MCAP sha256 {digest}"
    duration = float(traj.t[-1])
    common = f"{k} samples at {rate:g} Hz, {duration:.3f} s; {len(tracks)} track(s)"
    kinds = [s.kind for s in traj.segments]
    seams = [s.seam if s.kind == "track" else "" for s in traj.segments]
    warnings: list[str] = []
    with output_set():
        if options.urscript is not None:
            st = options.servo()
            on, off = st.hooks()
            header = [
                source,
                f"program {program_name(name)}: movej to the first sample, one servoj per sample ({common})",
                f"targets the {CONTROLLER_RATES[rate]} controller: servoj t = 1/{rate:g} Hz = {1 / rate:g} s",
                f"servoj lookahead_time {st.lookahead:g} s, gain {st.gain:g}; "
                f"movej v {st.movej_speed:g} rad/s, a {st.movej_acc:g} rad/s^2",
                f"arc hooks: '{on}' after each track's first sample, '{off}' after its last",
                "the servoj targets are the MCAP's /joint_states positions [rad], exact float64 digits",
                "try it in URSim first; the movej goes from wherever the arm is to the start",
            ]
            if st.arc_on is not None:
                header.append(
                    f"define {st.arc_on}() and {st.arc_off}() before running (e.g. installation script)"
                )
            write_atomic(
                options.urscript,
                lambda f: write_urscript(
                    f, name=name, q=smp.q, rate=rate, tracks=tracks, settings=st, header=header
                ),
            )
            if st.arc_do is None and st.arc_on is None:
                warnings.append(
                    f"{options.urscript}: no --arc-do, --arc-on/--arc-off: a dry run (arc hooks are comments)"
                )
        if options.ros2_goal is not None:
            header = [
                source,
                f"control_msgs/action/FollowJointTrajectory goal: {common}; first point: first sample, t 0",
                "positions, velocities: the MCAP's /joint_states; accelerations: /joint_trajectory; exact",
                "move the arm to the first point first: the controller rejects a start far from the robot",
                "send (a file under 128 KiB): " + SEND_GOAL.format(goal=options.ros2_goal.name),
                "larger: the rclpy client in the README (Run it on a robot)",
            ]
            vt = options.goal_velocity_tolerance
            write_atomic(
                options.ros2_goal,
                lambda f: write_goal_yaml(
                    f,
                    joint_names=smp.names,
                    time_ns=smp.time_ns,
                    q=smp.q,
                    qd=smp.qd,
                    qdd=smp.qdd,
                    path_tolerance=(options.path_tolerance, 0.0, 0.0),
                    goal_tolerance=(options.goal_tolerance, vt, 0.0),
                    goal_time_tolerance_ns=round(options.goal_time_tolerance * 1e9),
                    header=header,
                ),
            )
        if options.csv is not None:
            write_atomic(
                options.csv,
                lambda f: write_samples_csv(
                    f,
                    joint_names=smp.names,
                    t=smp.t,
                    q=smp.q,
                    qd=smp.qd,
                    segment=traj.segment,
                    kinds=kinds,
                    seams=seams,
                ),
            )
    if options.ros2_goal is not None:
        size = options.ros2_goal.stat().st_size
        if size > MAX_ARG_BYTES:
            warnings.append(
                f"{options.ros2_goal}: {size / 1024:.0f} KiB, too long for one command-line argument "
                f'(Linux: {MAX_ARG_BYTES // 1024} KiB), so `ros2 action send_goal ... "$(cat ...)"` fails; '
                "send it with a short rclpy client (README: Run it on a robot)"
            )
    return ExportResult(
        written=tuple(p for _flag, p in options.outputs()),
        samples=k,
        rate=rate,
        tracks=len(tracks),
        warnings=tuple(warnings),
    )


__all__ = ["MAX_SERVOJ", "ExportOptions", "ExportResult", "ExportUsageError", "check_outputs", "export_file"]
