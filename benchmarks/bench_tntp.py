"""Benchmarks for pipeline/planning/tntp.py (prints medians; no asserts).

Targets: solve_tntp on 10,000 waypoints x 64 states <= 50 ms; DP + second cost on
1,000 waypoints x 256 candidates <= 100 ms.

Instances: W "slots" are present at every waypoint; at each waypoint each slot's state is replaced by a
new one with probability 1/L (mean run length L). L = 1 is the degenerate worst case (no continuity at
all: every label lives one waypoint, the minimal list has one run per waypoint). Candidate joint values
follow a random walk per slot (0.01 rad steps) and jump when the state changes.

Run from the repository root: python benchmarks/bench_tntp.py
"""

import math
import statistics
import time

import numpy as np

from pipeline.planning.baselines import min_distance_ladder, nearest_ik_greedy, random_greedy_stats
from pipeline.planning.cost import CycleTimeModel, best_by_cost
from pipeline.planning.tntp import solve_tntp, solve_tntp_flat


def slots_instance(n, w, mean_len, seed=0, with_q=False):
    rng = np.random.default_rng(seed)
    renew = rng.random((n, w)) < 1.0 / mean_len
    renew[0] = True
    lab = np.cumsum(renew.ravel()).reshape(n, w) - 1  # new label at each renewal, slot-major order
    # forward fill within a slot: label of the latest renewal
    idx = np.where(renew, np.arange(n)[:, None], 0)
    np.maximum.accumulate(idx, axis=0, out=idx)
    lab = lab[idx, np.arange(w)[None, :]]
    perm = np.argsort(rng.random((n, w)), axis=1)  # arbitrary order inside each waypoint
    lab = np.take_along_axis(lab, perm, axis=1)
    out = {"labels": lab}
    if with_q:
        q = np.cumsum(rng.normal(0, 0.01, (n, w, 6)), axis=0)
        jump = np.cumsum(renew[..., None] * rng.uniform(-3, 3, (n, w, 6)), axis=0)
        out["q"] = np.take_along_axis(q + jump, perm[..., None], axis=1)
    return out


def median_ms(fn, repeat=7):
    ts = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return 1e3 * statistics.median(ts)


def bench_solve():
    n, w = 10_000, 64
    print(f"solve_tntp, {n} waypoints x {w} states (median of 7)")
    for mean_len in (500, 200, 50, 10, 2):
        lab = slots_instance(n, w, mean_len)["labels"]
        arrays = list(lab)  # per-waypoint int arrays, as States.state_sets() gives
        wp = np.repeat(np.arange(n), w)
        flat = lab.ravel()
        sol = solve_tntp(arrays)
        t_arr = median_ms(lambda arrays=arrays: solve_tntp(arrays))
        t_flat = median_ms(lambda flat=flat, wp=wp: solve_tntp_flat(wp, flat, n))
        sets = [set(r.tolist()) for r in lab]
        t_sets = median_ms(lambda sets=sets: solve_tntp(sets), repeat=3)
        print(
            f"  mean run {mean_len:4d}: runs {sol.run_label.size:6d}, reconf {sol.reconfigurations:5d}, "
            f"num_optimal ~ 10^{int(sol.num_optimal.bit_length() * math.log10(2)):<5d} | "
            f"arrays {t_arr:6.1f} ms, "
            f"flat {t_flat:7.1f} ms, python sets {t_sets:7.1f} ms"
        )


def bench_cost():
    n, w = 1000, 256
    print(f"best_by_cost (runs + DP + second cost), {n} waypoints x {w} candidates (median of 7)")
    for mean_len in (200, 50, 10):
        inst = slots_instance(n, w, mean_len, seed=1, with_q=True)
        lab, q = inst["labels"], inst["q"]
        wp = np.repeat(np.arange(n), w)
        st = lab.ravel()
        qq = q.reshape(-1, 6)
        model = CycleTimeModel(track_dt=np.full(n - 1, 0.02), vmax=np.full(6, np.pi), bridge_overhead=2.0)
        res = best_by_cost(wp, st, qq, model)
        t_dp = median_ms(lambda wp=wp, st=st: solve_tntp_flat(wp, st, n))
        t_all = median_ms(lambda wp=wp, st=st, qq=qq, model=model: best_by_cost(wp, st, qq, model))
        print(
            f"  mean run {mean_len:4d}: reconfigurations {res.reconfigurations:4d}, time {res.time:8.2f} s | "
            f"DP only {t_dp:6.1f} ms, DP + second cost {t_all:6.1f} ms"
        )
        if mean_len == 50:
            t_nik = median_ms(
                lambda wp=wp, st=st, qq=qq, model=model: nearest_ik_greedy(wp, st, qq, np.zeros(6), model),
                repeat=3,
            )
            t_lad = median_ms(
                lambda wp=wp, st=st, qq=qq, model=model: min_distance_ladder(wp, st, qq, model), repeat=3
            )
            sets = list(lab)
            t_rg = median_ms(lambda sets=sets: random_greedy_stats(sets), repeat=3)
            nik = nearest_ik_greedy(wp, st, qq, np.zeros(6), model)
            lad = min_distance_ladder(wp, st, qq, model)
            rg = random_greedy_stats(sets)
            print(
                f"    baselines: nearest-IK {nik.reconfigurations} reconf ({t_nik:.1f} ms), "
                f"ladder {lad.reconfigurations} reconf ({t_lad:.1f} ms), random-greedy mean "
                f"{rg.mean:.2f}, p_opt {rg.p_optimal:.2e} ({t_rg:.1f} ms)"
            )


if __name__ == "__main__":
    bench_solve()
    bench_cost()
