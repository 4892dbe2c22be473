"""The typer application object shared by the command modules."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

app = typer.Typer(
    name="seamplan",
    help="Plan UR-arm weld-seam trajectories with the fewest reconfigurations (MCAP output).",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)


SchedulerOption = Annotated[
    str | None,
    typer.Option(
        "--scheduler",
        help="Run on Dask distributed: tcp://HOST:PORT of a running scheduler, or 'local-cluster'.",
    ),
]
"""The ``--scheduler`` option of ``batch`` and ``place`` (None: a local process pool)."""


def shown(path) -> str:
    """A path as the user should read it: relative to the current folder when inside it, else absolute."""
    import os

    p = Path(str(path))
    try:
        return os.path.relpath(p) if p.is_absolute() and p.resolve().is_relative_to(Path.cwd()) else str(p)
    except (OSError, ValueError):
        return str(p)


def progress_bar(label: str, counts: str, console):
    """A rich progress bar for a long command (``batch``, ``place``), on ``console`` (stderr).

    Columns: ``label``, the bar, n/total, ``counts`` (a TextColumn template over the task's fields),
    elapsed time and ETA.
    """
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    return Progress(
        TextColumn(f"[bold]{label}[/bold]"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn(counts),
        TimeElapsedColumn(),
        TextColumn("ETA"),
        TimeRemainingColumn(),
        console=console,
        transient=False,
    )


def _version(value: bool) -> None:
    if value:
        from pipeline import __version__

        typer.echo(f"seamplan {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: Annotated[
        bool, typer.Option("--version", callback=_version, is_eager=True, help="Print the version and exit.")
    ] = False,
    data: Annotated[
        Path | None,
        typer.Option(
            "--data",
            help="Folder holding robots/ and workpieces/ (e.g. a checkout) instead of the installed copies; "
            "same as SEAMPLAN_DATA.",
        ),
    ] = None,
) -> None:
    """Plan UR-arm weld-seam trajectories with the fewest reconfigurations (MCAP output)."""
    if data is not None:
        from pipeline.resources import use_data

        use_data(data)
