"""Stable public import of the reconfiguration solver: ``from pipeline.tntp import solve_tntp``.

Outside tools import these names from here; the code lives in :mod:`pipeline.planning.tntp` (the DP),
:mod:`pipeline.planning.cost` (second cost) and :mod:`pipeline.planning.baselines`. Nothing inside
seamplan imports this module (the layers contract keeps it at the top).
"""

from pipeline.planning.baselines import (
    RandomGreedyStats,
    min_distance_ladder,
    nearest_ik_greedy,
    random_greedy_stats,
)
from pipeline.planning.cost import CandidatePath, CycleTimeModel, best_by_cost, evaluate_path
from pipeline.planning.tntp import Solution, solve_tntp, solve_tntp_flat

__all__ = [
    "CandidatePath",
    "CycleTimeModel",
    "RandomGreedyStats",
    "Solution",
    "best_by_cost",
    "evaluate_path",
    "min_distance_ladder",
    "nearest_ik_greedy",
    "random_greedy_stats",
    "solve_tntp",
    "solve_tntp_flat",
]
