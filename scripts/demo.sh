#!/usr/bin/env bash
# `make demo`: the paper's task end to end. Plans it with both models, replays
# the plan open loop, tracks it under the scenarios of examples/scenarios/,
# runs the pendulum study, writes the reports under OUT, prints a summary.
set -euo pipefail
OUT=${1:-out}
WIP=${WIP:-target/release/wip}
SPEC=examples/paper-4-waypoints.json
mkdir -p "$OUT"

echo "== Planning the paper's task (fig. 9) with both models"
for model in explicit implicit; do
  "$WIP" plan "$SPEC" --model "$model" --quiet -o "$OUT/plan-$model.json" --csv "$OUT/plan-$model.csv"
done
printf '\n%-10s %8s %10s %12s %16s %12s\n' model iters "solve (s)" "functions %" objective "max resid"
for model in explicit implicit; do
  python3 - "$OUT/plan-$model.json" <<'PY'
import json, sys
p = json.load(open(sys.argv[1]))
print(f"{p['model']:<10} {p['iterations']:>8} {p['solve_seconds']:>10.3f} {100*p['function_seconds']/max(p['solve_seconds'],1e-12):>12.1f} {p['objective']:>16.8e} {p['max_dynamics_residual']:>12.1e}")
PY
done

echo
echo "== Plans around obstacles (examples/obstacles-*.json)"
for spec in examples/obstacles-*.json; do
  name=$(basename "$spec" .json)
  "$WIP" plan "$spec" --quiet -o "$OUT/plan-$name.json"
  python3 - "$OUT/plan-$name.json" <<'PY'
import json, math, sys
p = json.load(open(sys.argv[1]))
r = p["robot_radius"]
s = p["states"]
pts = [(a[0], a[1]) for a in s] + [((a[0] + b[0]) / 2, (a[1] + b[1]) / 2) for a, b in zip(s, s[1:])]
c = min(math.hypot(x - o["x"], y - o["y"]) - o["radius"] - r for o in p["obstacles"] for x, y in pts)
print(f"{sys.argv[1]}: {p['status']}, {len(p['obstacles'])} obstacles, {p['iterations']} iterations, "
      f"{p['solve_seconds']:.3f} s, objective {p['objective']:.6e}, smallest clearance {c:.1e} m")
PY
  "$WIP" report "$OUT/plan-$name.json" -q -o "$OUT/report-$name.html"
done

echo
echo "== Waypoint tolerances (examples/tolerances.json: 0.3 m and 10° at each waypoint)"
"$WIP" plan examples/tolerances.json --quiet -o "$OUT/plan-tolerances.json"
python3 - "$OUT/plan-tolerances.json" "$OUT/plan-explicit.json" <<'PY'
import json, math, sys
p, exact = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
for w in p["waypoints"][1:-1]:
    s = p["states"][w["node"]]
    print(f"  waypoint at t = {w['t']:g} s: {math.hypot(s[0] - w['x'], s[1] - w['y']):.4f} m away "
          f"(tolerance {w['tolerance']['position']} m), heading off by {math.degrees(abs(s[2] - w['theta'])):.2f} deg")
print(f"  objective {p['objective']:.6e} with tolerances, {exact['objective']:.6e} exactly; {p['iterations']} iterations")
PY
"$WIP" report "$OUT/plan-tolerances.json" -q -o "$OUT/report-tolerances.html"

echo
echo "== Minimum time (examples/min-time.json: effort 1e-3, time 1, free final time)"
"$WIP" plan examples/min-time.json --quiet -o "$OUT/plan-min-time.json"
python3 - "$OUT/plan-min-time.json" <<'PY'
import json, sys
p = json.load(open(sys.argv[1]))
tau = p["bounds"]["tau_max"]
active = sum(1 for u in p["controls"] if max(abs(u[0]), abs(u[1])) >= tau * (1 - 1e-6))
print(f"  {p['status']}: final time {p['t'][-1]:.4f} s instead of 8 s (time scale {p['time_scale']:.4f}), "
      f"torque bound active on {active} of {p['n_steps']} steps; {p['iterations']} iterations")
PY
"$WIP" report "$OUT/plan-min-time.json" -q -o "$OUT/report-min-time.html"

echo
echo "== Replaying the explicit plan's controls open loop (fig. 11)"
"$WIP" replay "$OUT/plan-explicit.json" -o "$OUT/replay.json" | tail -3

if ls examples/scenarios/*.json >/dev/null 2>&1; then
  echo
  echo "== Tracking the plan in closed loop under disturbances"
  mkdir -p "$OUT/tracks"
  args=()
  for s in examples/scenarios/*.json; do
    args+=(--scenario "$s")
    name=$(basename "$s" .json)
    # One tracked run per scenario (the scenario's own controller) for the report.
    "$WIP" track "$OUT/plan-explicit.json" --scenario "$s" --seeds 1 -o "$OUT/tracks/$name.json" >/dev/null
  done
  "$WIP" track "$OUT/plan-explicit.json" "${args[@]}" --compare -o "$OUT/track-comparison.json"
fi

echo
echo "== The pendulum study (section 3)"
"$WIP" pendulum --method all --h 0.01 --t 100 --out "$OUT/pendulum" --sweep --report

echo
echo "== Reports"
tracks=()
if [ -d "$OUT/tracks" ]; then for t in "$OUT"/tracks/*.json; do tracks+=(--track "$t"); done; fi
"$WIP" report "$OUT/plan-explicit.json" "${tracks[@]}" -o "$OUT/report.html"
echo "report: $OUT/report.html; pendulum report: $OUT/pendulum/report.html; obstacle reports: $OUT/report-obstacles-*.html"
