"""The paper's task from Python: plan it with both models, replay the controls
open loop, track the plan through a push, plot it (if matplotlib is there)
and write the report. Run from the repository: python examples/python/paper.py [OUT]"""
import sys

import wip

out = sys.argv[1] if len(sys.argv) > 1 else "out/python"
plans = {model: wip.plan("examples/paper-4-waypoints.json", model=model) for model in ("explicit", "implicit")}
for model, plan in plans.items():
    print(f"{model:8} {plan.status.name}: objective {plan.objective:.6e}, {plan.iterations} iterations, {plan.solve_seconds:.3f} s")
plan = plans["explicit"]
drift = wip.replay(plan)
print(f"open loop: {drift.final_position_deviation:.3f} m off the plan at t = {drift.t[-1]:.2f} s")
run = wip.track(plan, {"pushes": [{"t": 1.0, "d_valpha": 2.0}]}, controller="tvlqr-dob")
print(f"tvlqr-dob through a push: fell {run.fell}, final position error {run.final_position_error:.2e} m")
print("report:", wip.report(plan, [run], f"{out}/report.html"))
try:
    import matplotlib.pyplot as plt
except ImportError:
    sys.exit(0)
plt.plot(plan.states[:, 0], plan.states[:, 1], label="plan")
plt.plot(run.states[:, 0], run.states[:, 1], "--", label="tracked through a push")
plt.axis("equal"), plt.legend(), plt.xlabel("x (m)"), plt.ylabel("y (m)")
plt.savefig(f"{out}/path.png")
