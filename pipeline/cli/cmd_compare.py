"""``seamplan compare``: the paper's Table II for one part (ours vs random-greedy, nearest-IK, ladder)."""

from __future__ import annotations

import json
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


def print_comparison(comp, console: Console) -> None:
    """Rich tables of a :class:`~pipeline.app.compare.Comparison`, one per seam."""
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
    of the random-greedy policy. See `pipeline/app/compare.py` for the precise definitions.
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
