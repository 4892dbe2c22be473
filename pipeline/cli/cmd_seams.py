"""``seamplan seams``: the weld joints found automatically in a CAD part or a spec's workpiece."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.markup import escape
from rich.table import Table

from pipeline.cli.app import app, shown
from pipeline.cli.cmd_inspect import require_file


@app.command("seams")
def seams_cmd(
    part: Annotated[
        Path, typer.Argument(help="A CAD file (STEP/STP, GLB/glTF, 3MF, OBJ, STL, PLY) or a spec.")
    ],
    as_json: Annotated[bool, typer.Option("--json", help="Print the seams as JSON (lengths in m).")] = False,
    png: Annotated[Path | None, typer.Option("--png", help="Draw the part with the seams labelled.")] = None,
    units: Annotated[
        str | None, typer.Option("--units", help="Length unit of an STL/OBJ/PLY file: m or mm.")
    ] = None,
    scale: Annotated[
        float | None, typer.Option("--scale", help="File numbers to metres (instead of --units).")
    ] = None,
    min_length: Annotated[float, typer.Option("--min-length", help="Drop shorter seams [mm].")] = 10.0,
    corner_angle: Annotated[
        float,
        typer.Option("--corner-angle", help="Split a seam where its interior angle is below this [deg]."),
    ] = 45.0,
    between: Annotated[
        str | None, typer.Option("--between", help="Only seams between two bodies: 'a,b'.")
    ] = None,
) -> None:
    """List the weld joints of a part, found automatically.

    Inside corners where two bodies touch or overlap (contact, intersection), and concave creases of a
    fused single body.

    One row per seam: name, kind (fillet, saddle, butt, groove), bodies, source, length [mm], closed or
    open, and the sharp corners kept inside it (interior angles; 180 = straight).
    """
    import os

    os.environ.setdefault("MPLBACKEND", "Agg")
    from pipeline.app.joints import find_joints, write_joints_png
    from pipeline.io.atomic import check_writable

    require_file(part, "a CAD file or a spec")
    if png is not None:
        check_writable(png)
    pair = None if between is None else [s.strip() for s in between.split(",")]
    joints = find_joints(
        part,
        units=units,
        scale=scale,
        min_length=min_length * 1e-3,
        corner_angle=math.radians(corner_angle),
        between=pair,
    )
    if png is not None:
        write_joints_png(joints, png)
    if as_json:
        typer.echo(json.dumps(joints.to_dict(), indent=1))
        return
    t = Table(title=f"weld joints of {escape(shown(part))} (bodies: {escape(', '.join(joints.bodies))})")
    for col in ("#", "name", "kind", "bodies", "source", "length [mm]", "closed", "corners [deg]"):
        t.add_column(col)
    for k, s in enumerate(joints.seams):
        corners = ", ".join(f"{math.degrees(a):.0f}" for a in s.corner_angles)
        t.add_row(
            str(k),
            escape(s.name),
            s.kind,
            escape(" / ".join(s.bodies)),
            s.source,
            f"{s.length * 1e3:.1f}",
            "closed" if s.closed else "open",
            corners,
        )
    Console().print(t)
    if png is not None:
        Console(stderr=True).print(f"wrote {escape(str(png))}")
