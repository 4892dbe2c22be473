"""``seamplan robots`` and ``seamplan tools``: what is installed."""

from __future__ import annotations

from rich.console import Console
from rich.table import Table

from pipeline.cli.app import app, shown
from pipeline.resources import list_robots, list_tools, robots_dir, tools_dir


@app.command("robots")
def robots_cmd() -> None:
    """List the bundled robot models (name, kinematics family, reach, controller rate, joint limits)."""
    from pipeline.robot.model import load_robot

    table = Table(title=f"robots in {shown(robots_dir())}")
    for col in ("name", "description", "kinematics", "reach [m]", "rate [Hz]", "joint limits [rad]"):
        table.add_column(col)
    for name in list_robots():
        r = load_robot(name)
        limits = ", ".join(
            f"±{hi:.2f}" if lo == -hi else f"{lo:.2f}..{hi:.2f}"
            for lo, hi in zip(r.lower, r.upper, strict=True)
        )
        table.add_row(name, r.description, r.family, f"{r.reach:.3f}", f"{r.controller_rate:g}", limits)
    Console().print(table)


@app.command("tools")
def tools_cmd() -> None:
    """List the bundled tools (name, TCP offset from the flange)."""
    from pipeline.robot.description import load_tool

    table = Table(title=f"tools in {shown(tools_dir())}")
    for col in ("name", "TCP xyz from tool0 [m]", "|TCP| [m]", "collision shapes", "tip shapes"):
        table.add_column(col)
    for name in list_tools():
        t = load_tool(name)
        p = t.T_tool0_tcp[:3, 3]
        xyz = "[" + ", ".join(f"{v:.4f}" for v in p) + "]"
        table.add_row(name, xyz, f"{(p @ p) ** 0.5:.4f}", str(len(t.shapes)), str(len(t.tip)))
    Console().print(table)


__all__ = ["robots_cmd", "tools_cmd"]
