"""Pictures of a planned trajectory file: state chart (paper Fig. 4), joints, TCP speed, 3D view, index.html.

``make_report(mcap, out_dir)`` reads the MCAP (trajectory, metadata and the plan record: the cell,
the seams and their state charts, so no spec is needed; ``spec=`` re-plans the seams from a spec
instead, and a mismatch with the file's track segments is reported as a warning) and writes, into
``out_dir`` (created if missing):

* ``state_chart_<seam>.png`` (one per reachable seam): x = arc length along the seam [mm]; every
  continuity state is one horizontal bar over the waypoints where it exists, coloured by its
  closed-form IK branch (8 colours, legend) and packed into lanes (states of one branch that never
  coexist share a lane, so the chart stays readable with hundreds of states); the chosen path is the
  black line, each reconfiguration a red dashed vertical line labelled R1, R2, ...; unreachable
  stretches are hatched. Below it a stacked strip shows, per waypoint, how many of the 8 physical IK
  branches (x tool spins) are valid or rejected and why (no_ik, limits, singular, self_collision,
  collision:<object>).
* ``torch_angles.png`` (plans with a torch-angle window only: ``process.work_angle_tolerance`` or
  ``travel_angle_tolerance`` > 0): one row per seam, work angle (left) and travel angle (right) [deg]
  vs arc length [mm], measured as ``seamplan verify`` measures them (pinocchio FK of the tracked
  samples in the seam frames, :func:`pipeline.app.verify.tracked_torch_angles`), one line per track;
  the window (nominal ± tolerance) shaded green, the nominal angle dashed, the bounds verify allows
  (± ``process.angle_tolerance`` more) red dotted.
* ``joints.png``: per joint, position (left column, with the joint limits) and velocity (right column,
  with +-the speed limit) vs time; track segments shaded green, bridges orange.
* ``tcp_speed.png``: TCP speed from FK of every trajectory sample (``robot.fk_tcp_batch``, central
  differences) and the seam speed ds/dt (speed of the torch's aim point along the seam), with the
  travel speed; the lower panel zooms into the tracks. A torch's TCP is on the seam, so the two
  agree; a TCP held off by ``process.standoff`` moves faster on the outside of a bend.
* ``scene.png``: 3D view of the part mesh (decimated to at most ``MAX_FACES`` triangles), box /
  sphere / cylinder obstacles as wireframes (floors and mesh obstacles are not drawn), the seams,
  the TCP path coloured by segment kind and the robot as a stick figure (origins of the URDF links in
  model order, then the TCP) at the start of every segment; the right panel zooms onto the seams
  (the part clipped to that box with manifold3d).
* ``index.html``: facts of the plan and every picture (relative links).

The pictures are drawn by :mod:`pipeline.app.figures`; the files are written as one set
(:func:`pipeline.io.atomic.output_set`): all of them are replaced, or none is.
"""

from __future__ import annotations

import contextlib
import html
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from pipeline.app.figures import (
    joints_figure,
    png_bytes,
    scene_figure,
    state_chart_figure,
    tcp_speed_figure,
    torch_angles_figure,
)
from pipeline.app.recorded import planned_cell
from pipeline.app.verify import tracked_torch_angles
from pipeline.errors import ExportError
from pipeline.io.atomic import one_line, output_set, write_atomic
from pipeline.io.mcap_read import read_mcap

Progress = Callable[[str], None]


@dataclass(frozen=True)
class ReportResult:
    """What :func:`make_report` wrote.

    Attributes:
        out_dir: the output folder.
        index: the ``index.html`` path.
        images: every PNG written, in page order.
        warnings: problems found (e.g. the re-planned path differs from the file's tracks).
    """

    out_dir: Path
    index: Path
    images: tuple[Path, ...]
    warnings: tuple[str, ...]


# ----------------------------------------------------------------------------------------------
# the report


def check_output_dir(out_dir: str | Path) -> Path:
    """Fail fast if ``out_dir`` cannot be (or become) a writable folder; nothing is created.

    Raises:
        ExportError: it is an existing non-directory, an ancestor is not a directory, or not writable.
    """
    import os

    p = Path(out_dir)
    if p.exists() and not p.is_dir():
        raise ExportError(f"{p}: exists and is not a directory; -o needs an output folder")
    anc = p
    while not anc.exists():
        anc = anc.parent
    if not anc.is_dir():
        raise ExportError(f"{p}: {anc} is not a directory")
    if not os.access(anc, os.W_OK | os.X_OK):
        raise ExportError(f"{p}: {anc} is not writable")
    return p


def _safe(name: str) -> str:
    return "".join(ch if ch.isalnum() or ch in "-_" else "_" for ch in name)


def _consistency(traj, charts) -> list[str]:
    planned = sorted((c.seam, i0, i1) for c in charts for i0, i1 in c.runs())
    in_file: list[tuple] = []
    prev = None
    for i in traj.segments:  # tracks cut at corner pivots (back to back, sharing a waypoint): one run
        if i.kind == "track" and prev is not None and prev.kind == "track" and prev.seam == i.seam:
            in_file[-1] = (i.seam, in_file[-1][1], i.i1)
        elif i.kind == "track":
            in_file.append((i.seam, i.i0, i.i1))
        prev = i
    in_file.sort()
    # a track may reach one waypoint further than its run at each end: the torch lands where it lifted off
    same = len(planned) == len(in_file) and all(
        a[0] == b[0] and abs(a[1] - b[1]) <= 1 and abs(a[2] - b[2]) <= 1
        for a, b in zip(planned, in_file, strict=True)
    )
    if not same:
        return [
            "the state charts' tracks differ from the file's track segments (the spec or the planner "
            f"changed since the file was written): charts {planned}, file {in_file}"
        ]
    return []


def _html(title: str, facts: list[tuple[str, str]], sections: list[tuple[str, str, str]], warnings) -> str:
    e = html.escape
    rows = "\n".join(f"<tr><th>{e(k)}</th><td>{e(v)}</td></tr>" for k, v in facts)
    warn = "".join(f'<p class="warn">warning: {e(w)}</p>\n' for w in warnings)
    secs = "\n".join(
        f"<section><h2>{e(h)}</h2><p>{e(cap)}</p>"
        f'<a href="{e(f)}"><img src="{e(f)}" alt="{e(h)}"></a></section>'
        for h, f, cap in sections
    )
    return (
        '<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">\n'
        f"<title>{e(title)}</title>\n<style>body{{font-family:sans-serif;max-width:1400px;margin:auto;padding:1em}}"
        "img{max-width:100%;border:1px solid #ddd}th{text-align:left;padding-right:1em}"
        ".warn{color:#b00}</style>\n</head><body>\n"
        f"<h1>{e(title)}</h1>\n{warn}<table>\n{rows}\n</table>\n{secs}\n</body></html>\n"
    )


def make_report(
    mcap: str | Path,
    out_dir: str | Path,
    *,
    spec: str | Path | None = None,
    progress: Progress | None = None,
) -> ReportResult:
    """Write the pictures and ``index.html`` of a trajectory file (see the module docstring).

    Args:
        mcap: trajectory file written by ``seamplan plan`` [path].
        out_dir: output folder [path]; created if missing.
        spec: spec to re-plan from (default: ``spec_file`` in the MCAP metadata).
        progress: called with a short stage name.

    Returns:
        The :class:`ReportResult`.

    Raises:
        ExportError: unreadable MCAP or unwritable output folder.
        SpecError: the spec is not found or invalid.
        SeamplanError: planning failed.
    """
    say = progress or (lambda _m: None)
    out = check_output_dir(out_dir)
    mcap = Path(mcap)
    say("read")
    loaded = read_mcap(mcap)
    traj = loaded.trajectory
    if spec is not None:
        say("plan")
    cell = planned_cell(loaded, mcap, spec)
    warnings = _consistency(traj, cell.charts)
    if tuple(traj.joint_names) != tuple(cell.robot.joint_names):
        warnings.append(f"joint names differ: file {traj.joint_names}, robot {cell.robot.joint_names}")
    figures: list[tuple[str, str, str, object]] = []  # (heading, file, caption, figure)
    say("state charts")
    charted = {c.seam for c in cell.charts}
    for seam in cell.seams:
        if seam.name not in charted:
            warnings.append(f"seam {seam.name}: no waypoint is reachable; no state chart")
    for chart in cell.charts:
        figures.append(
            (
                f"State chart: {chart.seam}",
                f"state_chart_{_safe(chart.seam)}.png",
                "Continuity states along the seam (bars, coloured by IK branch, packed into lanes), the "
                "chosen path (black), reconfigurations (red dashed), unreachable stretches (hatched); "
                "below: valid and rejected IK branches per waypoint by reason.",
                state_chart_figure(chart),
            )
        )
    window = cell.window
    if window.windowed:
        say("torch angles")
        angles = tracked_torch_angles(traj, cell.robot, cell.tool, cell.seam_poses(), window)
        figures.append(
            (
                "Torch angles",
                "torch_angles.png",
                "Work and travel angle along each seam (FK of the tracked samples, as verify measures "
                "them) against the window (green: nominal ± tolerance; dashed: nominal; red dotted: the "
                "window ± the angle tolerance verify allows).",
                torch_angles_figure(angles, window, cell.angle_tolerance),
            )
        )
    say("joints")
    figures.append(
        (
            "Joints",
            "joints.png",
            "Joint positions with limits (left) and velocities with speed limits (right); "
            "green: tracks, orange: bridges.",
            joints_figure(traj, cell.robot),
        )
    )
    figures.append(
        (
            "TCP speed",
            "tcp_speed.png",
            "TCP speed from forward kinematics of every sample and the seam speed ds/dt, against the "
            "travel speed.",
            tcp_speed_figure(traj, cell.robot, cell.tool, cell.travel_speed),
        )
    )
    say("3D view")
    figures.append(
        (
            "3D view",
            "scene.png",
            "Part, seams (red), TCP path (blue: track, orange: bridge) and the robot at each segment start.",
            scene_figure(cell, traj),
        )
    )
    say("render")
    rendered = [(h, f, cap, png_bytes(fig)) for h, f, cap, fig in figures]
    created = not out.exists()
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise ExportError(f"{out}: cannot create the output folder ({one_line(err)})") from None
    s = loaded.summary
    facts = [
        ("file", str(mcap)),
        ("cell", cell.source),
        ("robot", f"{cell.robot.name} + {cell.tool.name}"),
        ("duration", f"{traj.duration:.2f} s ({len(traj)} samples at {traj.rate:g} Hz)"),
        ("reconfigurations", str(s.get("reconfigurations", loaded.metadata.get("reconfigurations", "?")))),
        ("optimal branch sequences", str(s.get("num_optimal", loaded.metadata.get("num_optimal", "?")))),
        ("segments", ", ".join(i.label or i.kind for i in traj.segments)),
    ]
    if "welded_length" in s and "seam_length" in s:
        facts.append(("welded", f"{s['welded_length'] * 1000:.1f} of {s['seam_length'] * 1000:.1f} mm"))
    page = _html(
        f"seamplan report: {s.get('name', mcap.stem)}",
        facts,
        [(h, f, c) for h, f, c, _ in rendered],
        warnings,
    )
    images = []
    try:  # one set: every picture and index.html appear together (index.html last) or none does
        with output_set():
            for _h, f, _cap, data in rendered:
                images.append(write_atomic(out / f, lambda fh, d=data: fh.write(d)))
            index = write_atomic(out / "index.html", lambda fh: fh.write(page.encode()))
    except BaseException:
        if created:  # leave no empty folder behind either
            with contextlib.suppress(OSError):
                out.rmdir()
        raise
    return ReportResult(out_dir=out, index=index, images=tuple(images), warnings=tuple(warnings))


__all__ = ["ReportResult", "check_output_dir", "make_report"]
