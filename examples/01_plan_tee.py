"""Plan the bundled pipe tee from Python and look at what the planner found.

Run: python examples/01_plan_tee.py [OUT_DIR]
"""

import sys
import tempfile
from pathlib import Path

from pipeline.app.job import run_plan
from pipeline.resources import default_spec

out_dir = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(tempfile.mkdtemp())
result = run_plan(default_spec(), out_dir / "tee.mcap")
s = result.summary
print(
    f"{s['name']}: {s['waypoints']} waypoints, {s['reconfigurations']} reconfiguration(s), "
    f"{s['num_optimal']} optimal branch sequences, cycle time {s['cycle_time']:.1f} s"
)
for seam_plan in result.seam_plans:
    st = seam_plan.states
    print(
        f"  seam {seam_plan.seam.name}: {st.candidates.q.shape[0]} IK configurations in "
        f"{st.n_states} continuity states; rejected branches: {st.candidates.reason_totals()}"
    )
for seg in s["segments"]:
    print(f"  {seg['t0']:7.2f}..{seg['t1']:7.2f} s  {seg['kind']:6s} {seg['label']}")
print(f"wrote {result.mcap} and {result.plan_json}")
