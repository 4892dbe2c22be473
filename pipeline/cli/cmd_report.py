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
        typer.Option("--spec", help="Spec to re-plan from (default: the one recorded in the file)."),
    ] = None,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress display.")] = False,
) -> None:
    """Draw the state chart (paper Fig. 4), joint and TCP-speed plots and a 3D view into OUT/index.html.

    The candidates and continuity states are recomputed from the spec the file was planned from
    (deterministic); a mismatch with the file's tracks is reported as a warning.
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
