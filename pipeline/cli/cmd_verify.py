"""``seamplan verify``: re-check a trajectory file against its cell, independently of the planner."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.table import Table

from pipeline.cli.app import app
from pipeline.errors import ExitCode


@app.command("verify")
def verify_cmd(
    mcap: Annotated[Path, typer.Argument(help="Trajectory file written by `seamplan plan`.")],
    spec: Annotated[
        Path | None,
        typer.Option("--spec", help="Spec to verify against (default: the one recorded in the file)."),
    ] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print the checks as JSON.")] = False,
) -> None:
    """Check every sample: joint limits, collisions, TCP on the seam while tracking. Exit 5 on violations."""
    from pipeline.app.job import recorded_spec
    from pipeline.app.planner import load_context
    from pipeline.app.verify import verify_trajectory
    from pipeline.cell.load import load_spec
    from pipeline.io.mcap_read import read_mcap

    loaded = read_mcap(mcap)
    cell = load_spec(recorded_spec(loaded, mcap, spec))
    ctx = load_context(cell)
    seams = {s.name: s.poses_at for s in ctx.seams}
    res = verify_trajectory(
        loaded.trajectory, ctx.robot, ctx.tool, ctx.world, seams, free_spin=cell.planner.tool_spin is not None
    )
    if as_json:
        typer.echo(
            json.dumps(
                {
                    "ok": res.ok,
                    "samples": res.samples,
                    "duration": res.duration,
                    "checks": [c.__dict__ | {"ok": c.ok} for c in res.checks],
                },
                indent=2,
            )
        )
    else:
        table = Table(title=f"verify {mcap} ({res.samples} samples, {res.duration:.2f} s)")
        for col in ("check", "worst", "limit", "violations", "at t [s]", ""):
            table.add_column(col)
        for c in res.checks:
            table.add_row(
                c.name,
                f"{c.worst:.4g} {c.unit}",
                f"{c.limit:.4g} {c.unit}",
                str(c.violations),
                f"{c.t_worst:.3f}",
                "[green]ok[/green]" if c.ok else "[red]FAIL[/red]",
            )
        Console().print(table)
    if not res.ok:
        raise typer.Exit(ExitCode.VIOLATIONS)
