"""``seamplan batch``: plan a part library (folder or glob of specs) locally or on Dask distributed.

Exit codes: 0 every part ok or up to date; 6 at least one part failed or has nothing reachable
(status ``unreachable``: ``seamplan plan`` exits 7 for it; its files are written) (the batch still
finishes the others; see OUTDIR/summary.csv); 2 bad batch input (nothing matched, part-name clash, bad
``--scheduler``); 4 OUTDIR unusable (a file, under a file, not writable, used by another batch);
130 interrupted.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.table import Table

from pipeline.cli.app import SchedulerOption, app, progress_bar

_HELP = "\n\n".join(
    [
        "Plan every spec and CAD file of SOURCE (a folder of *.yaml/*.yml specs and CAD parts, or a "
        "quoted glob) into OUTDIR. A CAD part (STEP/STP, GLB/glTF, 3MF; STL/OBJ/PLY with a cell giving "
        "workpiece.units) is planned as `seamplan plan PART --cell CELL [--at ...]` plans it; its "
        "generated spec is OUTDIR/<part>.spec.yaml. The cell file and mesh files that specs name are "
        "no parts.",
        "Per part (the file stem): OUTDIR/<part>.mcap, <part>.plan.json and <part>.hash; plus "
        "OUTDIR/summary.csv and summary.json, one row per part. A re-run skips parts whose outputs are "
        "complete and whose spec (or CAD file + cell + --at) + meshes + robot/tool + seamplan-version "
        "hash is unchanged.",
        "Exit codes: 0 all parts ok (or up to date); 6 at least one part failed or is unreachable "
        "(nothing to weld; its files are still written) (the others are still planned); "
        "2 bad input (nothing matched, name clash, bad --scheduler, missing --cell); 4 OUTDIR not usable; "
        "130 interrupted.",
    ]
)


def _fmt(v, spec: str = "") -> str:
    return "" if v is None else format(v, spec)


def print_table(rows, console: Console) -> None:
    """The per-part summary as a rich table (errors are printed as lines, and are in summary.csv)."""
    table = Table(title="seamplan batch")
    for col in ("part", "status", "reconf.", "gaps", "cycle [s]", "unreach. [mm]", "wall [s]"):
        table.add_column(col, overflow="fold")
    colours = {
        "ok": "green",
        "skipped": "cyan",
        "unreachable": "magenta",
        "failed": "red",
        "cancelled": "yellow",
    }
    for r in rows:
        ul = None if r.unreachable_length is None else r.unreachable_length * 1000
        table.add_row(
            r.part,
            f"[{colours[r.status]}]{r.status}[/{colours[r.status]}]",
            _fmt(r.reconfigurations),
            _fmt(r.gaps),
            _fmt(r.cycle_time, ".2f"),
            _fmt(ul, ".1f"),
            _fmt(r.wall_time, ".1f"),
        )
    console.print(table)


@app.command("batch", help=_HELP)
def batch_cmd(
    source: Annotated[
        str, typer.Argument(help="Folder of spec and CAD files, a quoted glob, or one spec or CAD file.")
    ],
    out: Annotated[Path, typer.Option("-o", "--out", help="Output folder (created if missing).")],
    jobs: Annotated[
        int | None,
        typer.Option(
            "--jobs", "-j", min=1, help="Worker processes (pool / local cluster). Default: CPU count."
        ),
    ] = None,
    scheduler: SchedulerOption = None,
    recursive: Annotated[bool, typer.Option("--recursive", "-r", help="Also search sub-folders.")] = False,
    force: Annotated[bool, typer.Option("--force", help="Re-plan parts even if up to date.")] = False,
    cell: Annotated[
        Path | None,
        typer.Option("--cell", help="The cell (a spec without a workpiece file) CAD parts are planned in."),
    ] = None,
    at: Annotated[
        str | None,
        typer.Option(
            "--at", help="x,y,z[,yaw] (mm, deg) of every CAD part's footprint centre's lowest point."
        ),
    ] = None,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="Print nothing but errors.")] = False,
    as_json: Annotated[bool, typer.Option("--json", help="Print summary.json on stdout.")] = False,
) -> None:
    """Plan every spec and CAD file of SOURCE into OUTDIR (see the help text)."""
    from pipeline.app.batch import run_batch

    err = Console(stderr=True)
    show = not quiet and not as_json

    def report_failure(r) -> None:
        if r.status == "failed":
            err.print(
                f"seamplan: part {r.part} failed: {r.error}", markup=False, highlight=False, soft_wrap=True
            )
        elif r.status == "unreachable":
            err.print(
                f"seamplan: part {r.part}: nothing to weld, every seam waypoint is unreachable "
                f"(see {r.plan_json})",
                markup=False,
                highlight=False,
                soft_wrap=True,
            )

    if show:
        progress = progress_bar(
            "batch",
            "ok {task.fields[ok]}  skipped {task.fields[skipped]}  "
            "[magenta]unreachable {task.fields[unreachable]}[/magenta]  [red]failed {task.fields[failed]}",
            err,
        )
        state = {"task": None, "ok": 0, "skipped": 0, "unreachable": 0, "failed": 0}

        def on_start(total: int, cached: int) -> None:
            state["task"] = progress.add_task("batch", total=total, ok=0, skipped=0, unreachable=0, failed=0)

        def on_row(r) -> None:
            if r.status in state:
                state[r.status] += 1
            progress.update(
                state["task"],
                advance=1,
                ok=state["ok"],
                skipped=state["skipped"],
                unreachable=state["unreachable"],
                failed=state["failed"],
            )
            if r.status == "failed":
                progress.console.print(
                    f"seamplan: part {r.part} failed: {r.error}",
                    markup=False,
                    highlight=False,
                    soft_wrap=True,
                )
            elif r.status == "unreachable":
                progress.console.print(
                    f"seamplan: part {r.part}: nothing to weld, every seam waypoint is unreachable "
                    f"(see {r.plan_json})",
                    markup=False,
                    highlight=False,
                    soft_wrap=True,
                )

        with progress:
            result = run_batch(
                source, out, jobs=jobs, scheduler=scheduler, recursive=recursive, force=force,
                cell=cell, at=at, on_start=on_start, on_row=on_row,
            )  # fmt: skip
    else:
        result = run_batch(
            source, out, jobs=jobs, scheduler=scheduler, recursive=recursive, force=force,
            cell=cell, at=at, on_row=report_failure,
        )  # fmt: skip
    if as_json:
        typer.echo(json.dumps(result.summary, indent=2))
    elif show:
        print_table(result.rows, Console())
        Console().print(
            f"{result.count('ok')} planned, {result.count('skipped')} up to date, "
            f"{result.count('unreachable')} unreachable, {result.count('failed')} failed; "
            f"wrote {result.summary_csv} and {result.summary_json}"
        )
    result.raise_for_failures()
