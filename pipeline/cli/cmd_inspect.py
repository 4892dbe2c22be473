"""``seamplan inspect``: what is in a trajectory file (robot, duration, segments, topics, sizes)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.markup import escape
from rich.table import Table

from pipeline.cli.app import app, shown
from pipeline.errors import ExitCode


def require_file(path: Path, what: str = "an .mcap file") -> Path:
    """Exit 2 with a one-line message naming ``path`` unless it is an existing regular file."""
    if not path.exists():
        typer.echo(f"seamplan: error: {path}: no such file", err=True)
        raise typer.Exit(ExitCode.BAD_INPUT)
    if not path.is_file():
        typer.echo(f"seamplan: error: {path}: not a regular file (expected {what})", err=True)
        raise typer.Exit(ExitCode.BAD_INPUT)
    return path


def _size(n: int) -> str:
    for unit in ("B", "KiB", "MiB", "GiB"):
        if n < 1024 or unit == "GiB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.1f} {unit}"
        n /= 1024
    return f"{n} B"


def print_inspection(d: dict, console: Console) -> None:
    """Human-readable tables of an :func:`inspect_mcap` dict."""
    console.print(f"[bold]{escape(d['file'])}[/bold]  {_size(d['size_bytes'])}")
    console.print(
        f"robot {d['robot']} + {d['tool']}; spec {escape(shown(d['spec_file']))}\n"
        f"duration {d['duration']:.3f} s, {d['samples']} samples at {d['rate']:g} Hz; "
        f"reconfigurations {d['reconfigurations']}, optimal branch sequences {d['num_optimal']}"
    )
    t = Table(title="segments", title_justify="left")
    for col in ("#", "kind", "label", "t0 [s]", "t1 [s]", "seam", "s [mm]", "waypoints", "reason"):
        t.add_column(escape(col))
    for k, s in enumerate(d["segments"]):
        track = s["kind"] == "track"
        srange = f"{s['s0'] * 1000:.1f}..{s['s1'] * 1000:.1f}" if track and s["s0"] is not None else ""
        t.add_row(
            str(k),
            s["kind"],
            escape(s["label"]),
            f"{s['t0']:.3f}",
            f"{s['t1']:.3f}",
            escape(s.get("seam", "")) if track else "",
            srange,
            f"{s['i0']}..{s['i1']}" if track else "",
            escape(s.get("reason", "")),
        )
    console.print(t)
    t = Table(title=f"topics ({d['messages']} messages)", title_justify="left")
    for col in ("topic", "schema", "encoding", "messages"):
        t.add_column(col, justify="right" if col == "messages" else "left")
    for tp in d["topics"]:
        t.add_row(
            tp["topic"],
            tp["schema"],
            f"{tp['message_encoding']} / {tp['schema_encoding']}",
            str(tp["messages"]),
        )
    console.print(t)
    for name, keys in d["metadata"].items():
        console.print(f"metadata [bold]{escape(name)}[/bold]: {escape(', '.join(keys))}")
    record = [a for a in d["attachments"] if a["name"].startswith("seamplan/record")]
    for a in d["attachments"]:
        if a not in record:
            console.print(f"attachment {escape(a['name'])}: {_size(a['bytes'])}")
    if record:
        size = _size(sum(a["bytes"] for a in record))
        console.print(f"plan record (cell, seams, state charts): {len(record)} attachments, {size}")
    console.print(f"plan.json beside it: {d['plan_json']}")


@app.command("inspect")
def inspect_cmd(
    mcap: Annotated[Path, typer.Argument(help="Trajectory file written by `seamplan plan`.")],
    as_json: Annotated[bool, typer.Option("--json", help="Print the summary as JSON.")] = False,
) -> None:
    """Summarise a trajectory file: robot, duration, segments, reconfigurations, topics, sizes."""
    from pipeline.app.inspect import inspect_mcap

    d = inspect_mcap(require_file(mcap))
    if as_json:
        typer.echo(json.dumps(d, indent=2))
    else:
        print_inspection(d, Console())
