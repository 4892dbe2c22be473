"""``seamplan compare``: the paper's Table II for one part (ours vs random-greedy, nearest-IK, ladder)."""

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


def _num(v: float | None, fmt: str = ".3f") -> str:
    return "-" if v is None else format(v, fmt)


def _frac(f) -> str:
    """``a/b (p %)``, or just the percentage when the fraction is unwieldy."""
    s = str(f)
    pct = float(f) * 100
    tail = f"{pct:.3g} %" if pct >= 0.01 or pct == 0 else f"{float(f):.3g}"
    return f"{s} ({tail})" if len(s) <= 24 else tail


def _deg(rad: float) -> str:
    return f"{math.degrees(rad):.1f}°"


def print_window(w, console: Console) -> None:
    """Nominal-only vs windowed columns of a :class:`~pipeline.app.compare.WindowComparison`."""
    title = (
        f"torch-angle windows: work ±{_deg(w.work_angle_tolerance)}, "
        f"travel ±{_deg(w.travel_angle_tolerance)} (step {_deg(w.angle_step)}, max rate "
        f"{_deg(w.max_angle_rate)}/s, angle_weight {w.angle_weight:g}/rad); whole cell in weld order, "
        "before bridges"
    )
    t = Table(title=title, title_justify="left")
    t.add_column("")
    t.add_column("nominal only (tolerances 0)", justify="right")
    t.add_column("windowed", justify="right")
    n, x = w.nominal, w.windowed

    def mm(v: float) -> str:
        return f"{v * 1000:.1f} mm"

    def dev(r) -> str:
        return f"{_deg(r.max_deviation)} ({_deg(r.max_work_deviation)} / {_deg(r.max_travel_deviation)})"

    rows = (
        ("reconfigurations", lambda r: str(r.reconfigurations)),
        ("gaps", lambda r: str(r.gaps)),
        ("welded (no holes) / seam", lambda r: f"{mm(r.welded_length)} / {mm(r.seam_length)}"),
        ("unreachable", lambda r: mm(r.unreachable_length)),
        ("est. cycle time home to home", lambda r: f"{r.estimated_cycle_time:.2f} s"),
        ("orientation samples per waypoint", lambda r: str(r.samples)),
        ("largest deviation (work / travel)", dev),
        ("waypoints off nominal", lambda r: f"{r.deviating_waypoints} of {r.reachable_waypoints}"),
    )
    for label, f in rows:
        t.add_row(label, escape(f(n)), escape(f(x)))
    console.print(t)


def print_comparison(comp, console: Console) -> None:
    """Rich tables of a :class:`~pipeline.app.compare.Comparison`, one per seam (and the windows')."""
    from pipeline.app.compare import METHOD_TITLES

    console.print(f"[bold]{comp.name}[/bold]  robot {comp.robot} + {comp.tool}   ({shown(comp.spec)})")
    for sc in comp.seams:
        head = (
            f"seam {sc.seam}: {sc.length * 1000:.1f} mm, {sc.waypoints} waypoints, {sc.candidates} "
            f"candidates, {sc.states} states; optimum {sc.optimum} reconfiguration(s), "
            f"{sc.num_optimal} optimal sequences ({sc.num_optimal_physical} physical, 2π twins merged)"
        )
        if not sc.methods:
            console.print(head + " - nothing reachable, nothing to compare")
            continue
        t = Table(title=head, title_justify="left")
        for col, just in (
            ("method", "left"),
            ("reconf.", "right"),
            ("est. time home to home [s]", "right"),
            ("TCP track / total [m]", "right"),
            ("eff. T", "right"),
            ("joint track / 5-dim / total [rad]", "right"),
            ("eff. J", "right"),
            ("TCP box [m] (m³)", "right"),
            ("robot box [m] (m³)", "right"),
        ):
            t.add_column(escape(col), justify=just)
        for key, m in sc.methods.items():
            title = METHOD_TITLES[key] + (f" (seed {m.seed})" if m.seed is not None else "")
            boxes = []
            for b in (m.tcp_bbox, m.robot_bbox):
                d = b[1] - b[0]
                boxes.append(f"{d[0]:.2f}×{d[1]:.2f}×{d[2]:.2f} ({float(d.prod()):.3f})")
            t.add_row(
                title,
                str(m.reconfigurations),
                f"{m.estimated_time:.2f}",
                f"{m.tcp_tracking_length:.3f} / {m.tcp_length:.3f}",
                _num(m.efficiency_t),
                f"{m.joint_tracking_length:.2f} / {m.joint_length_5:.2f} / {m.joint_length:.2f}",
                _num(m.efficiency_j),
                *boxes,
            )
        rg = sc.random_greedy
        t.add_row(
            "random-greedy, exact expectation",
            f"{float(rg.mean):.2f}",
            *(["-"] * 7),
        )
        console.print(t)
        rp = sc.random_greedy_physical
        console.print(
            f"random-greedy over the planner's states (2π twins distinct): mean {float(rg.mean):.3f} "
            f"reconfigurations, P(optimal) = {_frac(rg.p_optimal)}; over the {rg.leaves:.4g} leaves of its "
            f"choice tree: mean {float(rg.unweighted_mean):.3f}, chance of optimal "
            f"{_frac(rg.unweighted_p_optimal)}"
        )
        free = (
            ""
            if rp.optimum == rg.optimum
            else f"; physical optimum {rp.optimum} < {rg.optimum}: switching between twins is free there"
        )
        console.print(
            f"paper's statistics (Table II), physical labels (2π twins merged): over the {rp.leaves:.4g} "
            f"leaves of its choice tree mean {float(rp.unweighted_mean):.3f}, chance of optimal "
            f"{_frac(rp.unweighted_p_optimal)}{free}"
        )
        h = Table(title="random-greedy distribution of reconfigurations (exact)", title_justify="left")
        for col in ("reconf.", "probability", "leaves", "leaves, physical", ""):
            h.add_column(col, justify="right" if col else "left")
        pmax = max(float(p) for p in rg.distribution.values())
        for k in sorted(set(rg.distribution) | set(rp.leaf_distribution)):
            pf = max(float(rg.distribution.get(k, 0)), 0.0)
            mark = " ← optimum" if k == rg.optimum else ""
            mark += " ← physical optimum" if k == rp.optimum != rg.optimum else ""
            bar = "█" * max(int(round(30 * pf / pmax)), 1 if pf > 0 else 0)
            h.add_row(
                str(k),
                f"{pf:.4f}" if pf >= 1e-4 or pf == 0 else f"{pf:.2e}",
                f"{rg.leaf_distribution.get(k, 0):.3g}",
                f"{rp.leaf_distribution.get(k, 0):.3g}",
                bar + mark,
            )
        console.print(h)
    if comp.window is not None:
        print_window(comp.window, console)


@app.command("compare")
def compare_cmd(
    spec: Annotated[Path, typer.Argument(help="Spec file (YAML).")],
    as_json: Annotated[bool, typer.Option("--json", help="Print the comparison as JSON.")] = False,
    seed: Annotated[
        int | None,
        typer.Option("--seed", help="Seed of the random-greedy sample (default: planner.seed of the spec)."),
    ] = None,
) -> None:
    """Compare our plan with random-greedy, nearest-IK and min-joint-distance baselines (paper Table II).

    Metrics per method: reconfigurations, estimated cycle time (home to home: approach, seam, return;
    the same model for every method), TCP and joint path lengths with the
    tracking share (efficiency T and J), and the workspace bounding boxes; plus the exact distribution
    of the random-greedy policy. With a torch-angle window (process.work_angle_tolerance or
    travel_angle_tolerance > 0) also the whole cell planned with and without its windows, side by
    side (JSON: "window"). See `pipeline/app/compare.py` for the precise definitions.
    """
    from pipeline.app.compare import compare_spec

    err = Console(stderr=True)
    if as_json:
        comp = compare_spec(spec, seed=seed)
        typer.echo(json.dumps(comp.to_dict(), indent=2))
        return
    with err.status("comparing ...") as status:
        comp = compare_spec(spec, seed=seed, progress=lambda m: status.update(f"{m} ..."))
    print_comparison(comp, Console())
