"""``seamplan plan``: plan a spec end to end and write MCAP + plan.json."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console

from pipeline.cli.app import app
from pipeline.resources import default_spec


def print_summary(s: dict, console: Console) -> None:
    """Human-readable summary of a plan.json dict."""
    console.print(f"[bold]{s['name']}[/bold]  robot {s['robot']} + {s['tool']}   {s['waypoints']} waypoints")
    console.print(
        f"reconfigurations [bold]{s['reconfigurations']}[/bold] (gaps {s['gaps']}), "
        f"optimal branch sequences {s['num_optimal']} ({s['num_optimal_physical']} physical, 2π twins "
        "merged)"
    )
    console.print(f"cycle time {s['cycle_time']:.2f} s (estimated {s['estimated_cycle_time']:.2f} s)")
    seq = s.get("sequence") or []
    if len(seq) > 1:  # the weld sequence (planner.order) and what it gains in the air
        shown = ", ".join(e["seam"] + (" reversed" if e["direction"] == "reverse" else "") for e in seq)
        console.print(
            f"weld order ({s['order'] if isinstance(s['order'], str) else 'listed'}): {shown}; air "
            f"{s['air_time']:.2f} s estimated (spec order {s['air_time_given']:.2f} s)"
        )
    extra = f"; overlap {s['overlap_length'] * 1000:.1f} mm" if s["overlap_length"] else ""
    console.print(
        f"welded {s['welded_length'] * 1000:.1f} mm of {s['seam_length'] * 1000:.1f} mm; "
        f"unreachable {s['unreachable_length'] * 1000:.1f} mm; holes {s['hole_length'] * 1000:.1f} mm{extra}"
    )
    for h in s["holes"]:
        console.print(f"  hole {h['seam']} s={h['s0'] * 1000:.2f}..{h['s1'] * 1000:.2f} mm (not welded)")
    for r in s["unreachable"]:
        why = ", ".join(f"{k} {v}" for k, v in sorted(r["reasons"].items(), key=lambda kv: -kv[1]))
        console.print(f"  unreachable {r['seam']} s={r['s0'] * 1000:.1f}..{r['s1'] * 1000:.1f} mm: {why}")
    for sd in s["slowdowns"]:
        console.print(
            f"  slowdown {sd['seam']} s={sd['s0'] * 1000:.1f}..{sd['s1'] * 1000:.1f} mm to "
            f"{sd['v_min'] * 1000:.2f} mm/s (joint {sd['joint'] + 1} {sd['limit']})"
        )
    for sm in s["seams"]:
        ta = sm.get("torch_angles") or {}
        (w0, w1), (t0, t1) = ta.get("work_window", (0, 0)), ta.get("travel_window", (0, 0))
        if w0 != w1 or t0 != t1:  # a seam planned with torch-angle windows
            console.print(
                f"  torch angles {sm['name']}: {ta['deviated_waypoints']} of {sm['waypoints']} waypoints off "
                f"nominal, largest {math.degrees(ta['max_deviation']):.1f} deg (work "
                f"{math.degrees(ta['max_work_deviation']):.1f}, travel "
                f"{math.degrees(ta['max_travel_deviation']):.1f}), turning at most "
                f"{math.degrees(ta.get('max_turn_rate', ta['max_sample_turn_rate'])):.1f} deg/s"
            )
    for name, b in s["baselines"].items():
        if b:
            rg = b["random_greedy"]
            console.print(
                f"  {name}: random-greedy mean {rg['mean']:.2f} (p_optimal {rg['p_optimal']:.3f}), "
                f"nearest-IK {b['nearest_ik']['reconfigurations']}, ladder {b['ladder']['reconfigurations']}"
            )


@app.command("plan")
def plan_cmd(
    spec: Annotated[
        Path | None,
        typer.Argument(help="Spec file (YAML). Default: the bundled pipe tee.", show_default=False),
    ] = None,
    out: Annotated[
        Path | None, typer.Option("-o", "--out", help="Output MCAP. Default: outputs/<name>.mcap.")
    ] = None,
    candidates: Annotated[
        Path | None, typer.Option("--candidates", help="Also write every candidate configuration (.npz).")
    ] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print the plan.json summary on stdout.")] = False,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress display.")] = False,
    cell: Annotated[
        Path | None,
        typer.Option(
            "--cell", help="With a CAD part: the cell (a spec without a workpiece file) to plan it in."
        ),
    ] = None,
    at: Annotated[
        str | None,
        typer.Option(
            "--at", help="With a CAD part: x,y,z[,yaw] (mm, deg) of its footprint centre's lowest point."
        ),
    ] = None,
) -> None:
    """Plan SPEC or a CAD part: fewest reconfigurations, then shortest cycle time; OUT.mcap + OUT.plan.json.

    SPEC may be a CAD file (STEP/STP, GLB/glTF, 3MF; OBJ/STL/PLY with a --cell whose workpiece.units
    gives their unit): it is planned with every weld joint found automatically, in the default cell
    (UR5 + torch22, a table at z = 0, the part on it 450 mm in front of the robot) or in --cell's,
    placed by --at; the generated spec is written as OUT.spec.yaml.
    """
    from pipeline.app.cadcell import is_cad_file, part_spec_text, write_part_spec
    from pipeline.app.job import NOTHING_REACHABLE_EXIT, run_plan
    from pipeline.errors import SpecError

    spec = spec or default_spec()
    part_spec = None
    if is_cad_file(spec):
        text = part_spec_text(spec, cell=cell, at=at)
        out = out or Path("outputs") / f"{spec.stem}.mcap"
        part_spec = write_part_spec(text, out)  # OUT.spec.yaml: what plan.json's "spec" names
        spec = part_spec
    elif cell is not None or at is not None:
        raise SpecError(
            f"{spec}: --cell and --at are for a CAD part "
            "(valid: a .step/.stp/.glb/.gltf/.3mf/.obj/.stl/.ply file)"
        )
    err = Console(stderr=True)
    try:
        if quiet or as_json:
            result = run_plan(spec, out, candidates=candidates)
        else:
            with err.status("planning ...") as status:
                result = run_plan(
                    spec, out, candidates=candidates, progress=lambda m: status.update(f"{m} ...")
                )
    except BaseException:
        if part_spec is not None:  # nothing partial left: the generated spec goes with the failed run
            part_spec.unlink(missing_ok=True)
        raise
    if as_json:
        typer.echo(json.dumps(result.summary, indent=2))
    elif not quiet:
        print_summary(result.summary, Console())
        Console().print(f"wrote {result.mcap} and {result.plan_json}")
    if result.plan is None:
        err.print(f"seamplan: nothing to weld: every seam waypoint is unreachable (see {result.plan_json})")
        raise typer.Exit(NOTHING_REACHABLE_EXIT)
