"""``seamplan place``: where to put the part so that it welds with the fewest reconfigurations.

Exit codes: 0 done (the best placement may still leave something unreachable: see placement.json);
2 bad input (spec, a grid flag, --jobs/--scheduler); 3 no grid point can be planned; 4 OUTDIR
unusable; 130 interrupted (the done points are saved; a re-run resumes).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console

from pipeline.cli.app import SchedulerOption, app, progress_bar, shown

_HELP = "\n\n".join(
    [
        "Score a grid of part offsets added to the spec's workpiece.pose (in the spec's length and angle "
        "units; each axis START:STOP:N = N evenly spaced values from START to STOP, axes left out stay at "
        "0) by unreachable length, reconfigurations, gaps and estimated cycle time (the planner without "
        "bridges, timing or export). Robot, tool, obstacles and seams are built once; only the part moves.",
        "Writes OUTDIR/placement.json and placement.csv (every point; lengths in m, times in s, offsets in "
        "the spec's units), a heat map per (dz, dyaw) plane (heatmap_dz<dz>_dyaw<dyaw>.png) and "
        "<name>.best.yaml, the spec at the best pose (never worse than the spec's own pose, which is "
        "always scored). A re-run with an unchanged spec reuses the points already done.",
        "Exit codes: 0 done; 2 bad input; 3 no point can be planned; 4 OUTDIR not usable; 130 interrupted "
        "(done points saved).",
    ]
)


def _range_opt(axis: str, unit: str):
    # START:STOP:N in the help (typer's rich help would show the a:b:n of the docs with an emoji for :b:)
    return typer.Option(
        f"--{axis}",
        metavar="START:STOP:N",
        help=f"Offsets along {axis}: N evenly spaced values from START to STOP, in the spec's {unit} unit.",
    )


def _fmt_row(r: dict | None, units: dict) -> str:
    if r is None:
        return "-"
    if r.get("error"):
        return f"cannot be planned: {r['error']}"
    return (
        f"reconfigurations {r['reconfigurations']} (gaps {r['gaps']}), estimated cycle time "
        f"{r['estimated_cycle_time']:.2f} s, unreachable {r['unreachable_length'] * 1000:.1f} mm"
    )


@app.command("place", help=_HELP)
def place_cmd(
    spec: Annotated[Path, typer.Argument(help="The spec file.")],
    x: Annotated[str | None, _range_opt("x", "length")] = None,
    y: Annotated[str | None, _range_opt("y", "length")] = None,
    z: Annotated[str | None, _range_opt("z", "length")] = None,
    yaw: Annotated[str | None, _range_opt("yaw", "angle")] = None,
    out: Annotated[
        Path | None, typer.Option("-o", "--out", help="Output folder (default outputs/<spec stem>-place).")
    ] = None,
    jobs: Annotated[
        int | None,
        typer.Option("--jobs", "-j", help="Worker processes (1: in this process). Default: CPU count."),
    ] = None,
    scheduler: SchedulerOption = None,
    refine: Annotated[
        int,
        typer.Option(
            "--refine",
            help="Rounds of local refinement around the best point (round k: neighbours at 2^-k grid "
            "steps along every axis with several values). Default 0: the grid only.",
        ),
    ] = 0,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="Print nothing but errors.")] = False,
    as_json: Annotated[bool, typer.Option("--json", help="Print placement.json on stdout.")] = False,
) -> None:
    """Score part placements (see the help text)."""
    from pipeline.app.place import Grid, run_place
    from pipeline.errors import PlanningError

    grid = Grid.parse(x=x, y=y, z=z, yaw=yaw)
    out_dir = out if out is not None else Path("outputs") / f"{spec.stem}-place"
    show = not quiet and not as_json
    err = Console(stderr=True)
    if show:
        progress = progress_bar("place", "reused {task.fields[reused]}", err)
        state: dict = {}

        def on_start(total: int, reused: int) -> None:
            if "task" in state:  # a refinement round adds points
                progress.update(state["task"], total=total, reused=reused)
                return
            state["task"] = progress.add_task("place", total=total, completed=reused, reused=reused)

        def on_progress(n: int) -> None:
            progress.update(state["task"], advance=n)

        with progress:
            res = run_place(
                spec, out_dir, grid, jobs=jobs, scheduler=scheduler, refine=refine, on_start=on_start,
                on_progress=on_progress,
            )  # fmt: skip
    else:
        res = run_place(spec, out_dir, grid, jobs=jobs, scheduler=scheduler, refine=refine)
    s = res.summary
    if as_json:
        typer.echo(json.dumps(s, indent=2))
    elif show:
        u = s["units"]
        lines = [
            f"{s['name']}  {len(res.rows)} grid points, the spec pose"
            + (f" and {len(s['refined'])} refinement points" if s["refined"] else "")
            + f": {res.computed} scored now, {res.reused} reused from an earlier run",
            f"spec pose: {_fmt_row(res.spec_pose, u)}",
        ]
        if res.best is not None:
            b = res.best
            lines.append(
                f"best: dx {b['dx']:g}, dy {b['dy']:g}, dz {b['dz']:g} [{u['length']}], dyaw {b['dyaw']:g} "
                f"[{u['angle']}]: {_fmt_row(b, u)}"
            )
        lines.append(
            f"wrote {shown(res.files[0])}, " + ", ".join(f.name for f in res.files[1:]),
        )
        for line in lines:
            typer.echo(line)
    if res.best is None:
        raise PlanningError(f"{shown(res.files[0])}: no placement of the grid can be planned (see 'error')")
