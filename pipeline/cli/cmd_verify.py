"""``seamplan verify``: re-check a trajectory file against its cell, independently of the planner."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.table import Table

from pipeline.cli.app import app, shown
from pipeline.errors import ExitCode


@app.command("verify")
def verify_cmd(
    mcap: Annotated[Path, typer.Argument(help="Trajectory file written by `seamplan plan`.")],
    spec: Annotated[
        Path | None,
        typer.Option(
            "--spec",
            help="Verify against this spec's cell and tolerances (default: the cell stored in the file).",
        ),
    ] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print the checks as JSON.")] = False,
) -> None:
    """Check every sample: joint limits, collisions, TCP on the seam while tracking. Exit 5 on violations."""
    from pipeline.app.verify import verify_file

    res, cell = verify_file(mcap, spec)
    if as_json:
        typer.echo(
            json.dumps(
                {
                    "ok": res.ok,
                    "samples": res.samples,
                    "cell": cell.source,
                    "duration": res.duration,
                    "checks": [c.__dict__ | {"ok": c.ok} for c in res.checks],
                },
                indent=2,
            )
        )
    else:
        title = f"verify {mcap} ({res.samples} samples, {res.duration:.2f} s)"
        table = Table(title=title, caption=f"against the cell of {shown(cell.source)}")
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
