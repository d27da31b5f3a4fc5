"""A parameter sweep from Python: the paper's task for bodies from light to
heavy, each plan warm-started from the previous one, tracked through a push;
one row each, and a plot of objective against mass if matplotlib is there.

    python examples/python/sweep.py [OUT] [--quick]

(`wip.batch` runs the same jobs on every core, resumably: see docs/PYTHON.md.)"""
import sys

import numpy as np

import wip

args = [a for a in sys.argv[1:] if not a.startswith("--")]
out = args[0] if args else "out/python"
masses = [0.2, 0.4] if "--quick" in sys.argv else np.linspace(0.15, 0.6, 10)
base = wip.Spec("examples/paper-4-waypoints.json")
push = {"pushes": [{"t": 1.0, "d_valpha": 2.0}]}

rows, previous = [], None
print(f"{'mb (kg)':>8} {'objective':>13} {'iters':>6} {'peak |τ| (N m)':>15} {'push: final error (m)':>22}")
for mb in masses:
    spec = base.with_overrides({"params": {"mb": float(mb)}})
    plan = wip.plan(spec, init=previous) if previous is not None else wip.plan(spec)
    if not plan.converged:
        print(f"{mb:8.3f} {plan.status.name}: {plan.message}")
        continue
    run = wip.track(plan, push, controller="tvlqr-dob")
    peak = np.abs(plan.controls).max()
    print(f"{mb:8.3f} {plan.objective:13.6e} {plan.iterations:6d} {peak:15.4f} {run.final_position_error:22.2e}")
    rows.append((mb, plan.objective))
    previous = plan

try:
    import matplotlib.pyplot as plt
except ImportError:
    sys.exit(0)
import os

os.makedirs(out, exist_ok=True)
plt.plot(*zip(*rows), "o-")
plt.xlabel("body mass mb (kg)"), plt.ylabel("objective (19)")
plt.savefig(f"{out}/sweep.png")
