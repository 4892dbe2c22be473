"""``seamplan report``: pictures of a trajectory file (state chart, joints, TCP speed, 3D) + index.html."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console

from pipeline.cli.app import app
from pipeline.cli.cmd_inspect import require_file


@app.command("report")
def report_cmd(
    mcap: Annotated[Path, typer.Argument(help="Trajectory file written by `seamplan plan`.")],
    out: Annotated[Path, typer.Option("-o", "--out", help="Output folder (created if missing).")],
    spec: Annotated[
        Path | None,
        typer.Option("--spec", help="Re-plan the seams from this spec (default: the plan in the file)."),
    ] = None,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress display.")] = False,
) -> None:
    """Draw the state chart (paper Fig. 4), joint and TCP-speed plots and a 3D view into OUT/index.html.

    Everything comes from the file (its plan record holds the cell, the seams and their state charts);
    with --spec the seams are re-planned from that spec and a mismatch with the file's tracks is a warning.
    """
    import os

    os.environ.setdefault("MPLBACKEND", "Agg")
    from pipeline.app.report import check_output_dir, make_report

    require_file(mcap)
    if spec is not None:
        require_file(spec, "a spec file")
    check_output_dir(out)
    if quiet:
        res = make_report(mcap, out, spec=spec)
    else:
        with Console(stderr=True).status("report ...") as status:
            res = make_report(mcap, out, spec=spec, progress=lambda m: status.update(f"{m} ..."))
    err = Console(stderr=True)
    for w in res.warnings:
        err.print(f"[yellow]warning:[/yellow] {w}")
    if not quiet:
        Console().print(
            f"wrote {res.index} and {len(res.images)} pictures: " + ", ".join(p.name for p in res.images)
        )
