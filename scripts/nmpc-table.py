#!/usr/bin/env python3
"""The nmpc closed-loop table of docs/PERFORMANCE.md: every target
scenario tracked with nmpc at its default settings on the paper's plan
(`crates/wip-track/tests/data/paper-plan.json`), with both linear solvers
for the timing rows. Usage:
scripts/nmpc-table.py [--json PATH] [WIP_BINARY] [threads] [FILTER]
(FILTER: only the rows whose label contains it, e.g. "100 Hz"; --json: the
rows also as JSON, which `make bench` puts in docs/PERFORMANCE.md).
NMPC_EXTRA='{"weights": {...}}' overrides nmpc settings in every row (to
compare other settings against the defaults); NMPC_EXTRA='{"budget":
{"period_share": 0.4}}' runs the rows in real time
(the default budget is iterations only: the same results on any machine).

Seeds run on `threads` threads (default 1, so that the solve times are those
of one core, as one controller on a robot; the results are the same with
more unless a real-time budget is given)."""
import json, os, subprocess, sys, tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ARGS = sys.argv[1:]
JSON_OUT = None
if ARGS[:1] == ["--json"]:
    JSON_OUT, ARGS = ARGS[1], ARGS[2:]
BIN = ARGS[0] if len(ARGS) > 0 else os.path.join(ROOT, "target/release/wip")
THREADS = int(ARGS[1]) if len(ARGS) > 1 else 1
FILTER = ARGS[2] if len(ARGS) > 2 else ""
EXTRA = json.loads(os.environ.get("NMPC_EXTRA", "{}"))
PLAN = os.path.join(ROOT, "crates/wip-track/tests/data/paper-plan.json")
SC = os.path.join(ROOT, "examples/scenarios")
MPN = {"plant_scale": {"mb": 1.2, "b": 1.1}, "pushes": [{"t": 1.0, "d_valpha": 2.0}],
       "torque_noise": 0.005, "seeds": 20}
ROWS = [
    ("nominal", {}, {}),
    ("push 2 rad/s at 1 s", {"pushes": [{"t": 1.0, "d_valpha": 2.0}]}, {}),
    ("mismatch mb×1.2, b×1.1", {"plant_scale": {"mb": 1.2, "b": 1.1}}, {}),
    ("mismatch-push2-noise (20)", "mismatch-push2-noise.json", {}),
    ("mismatch-push2-noise, MUMPS (20)", "mismatch-push2-noise.json", {"linear_solver": "mumps"}),
    ("mismatch-push2-noise, delay one-step (20)", "mismatch-push2-noise-delay.json", {}),
    ("untuned: nmpc-inertia-push-back (20)", "nmpc-inertia-push-back.json", {}),
    ("untuned: nmpc-two-pushes-late (20)", "nmpc-two-pushes-late.json", {}),
    ("untuned: nmpc-sensor-noise-mismatch (20)", "nmpc-sensor-noise-mismatch.json", {}),
    ("untuned: nmpc-saturation-mismatch-push (20)", "nmpc-saturation-mismatch-push.json", {}),
    ("20 Hz on a plant of 10 substeps: nominal", {"substeps": 10}, {}),
    ("20 Hz on a plant of 10 substeps: mismatch-push2-noise (20)", dict(MPN, substeps=10), {}),
    ("100 Hz plant rate, 1 s horizon: push", {"pushes": [{"t": 1.0, "d_valpha": 2.0}], "substeps": 5,
        "controller_rate": "plant"}, {"horizon": 1.0}),
    ("100 Hz plant rate, 1 s horizon: push, MUMPS", {"pushes": [{"t": 1.0, "d_valpha": 2.0}], "substeps": 5,
        "controller_rate": "plant"}, {"horizon": 1.0, "linear_solver": "mumps"}),
    ("100 Hz plant rate, 1 s horizon: mismatch-push2-noise (20)", dict(MPN, substeps=5, controller_rate="plant"),
        {"horizon": 1.0}),
    ("100 Hz plant rate, 1 s horizon: mismatch-push2-noise, delay one-step (20)",
        dict(MPN, substeps=5, controller_rate="plant"), {"horizon": 1.0, "delay": "one-step"}),
] + [
    (f"100 Hz plant rate, 1 s horizon: untuned {name} (20)",
        dict(json.load(open(os.path.join(SC, f"{name}.json"))), substeps=5, controller_rate="plant"),
        {"horizon": 1.0})
    for name in ["nmpc-inertia-push-back", "nmpc-two-pushes-late", "nmpc-sensor-noise-mismatch",
                 "nmpc-saturation-mismatch-push"]
]

def main():
    tmp = tempfile.mkdtemp(prefix="nmpc-table-")
    print("| scenario | fell | final error worst (median) m | step solve median / p99 / max ms | CPU p99 ms | period ms | iterations median / max | deadline misses (waiting for a core) | fallback steps (of them stopped iterates applied) |")
    print("|---|---|---|---|---|---|---|---|---|")
    rows = []
    for i, (label, sc, nmpc) in enumerate(ROWS):
        if FILTER not in label:
            continue
        if isinstance(sc, str):
            sc = json.load(open(os.path.join(SC, sc)))
        sc = dict(sc)
        sc["controller"] = "nmpc"
        sc["name"] = f"row{i}"
        n = dict(sc.get("nmpc", {}))
        n.update(nmpc)
        n.update(EXTRA)
        n["threads"] = THREADS
        sc["nmpc"] = n
        p = os.path.join(tmp, f"row{i}.json")
        o = os.path.join(tmp, f"row{i}-out.json")
        json.dump(sc, open(p, "w"))
        r = subprocess.run([BIN, "track", PLAN, "--scenario", p, "-o", o, "-q"], capture_output=True, text=True)
        if r.returncode != 0:
            print(f"| {label} | error: {r.stderr.strip()[:200]} |")
            rows.append({"label": label, "error": r.stderr.strip()[:200]})
            continue
        d = json.load(open(o))
        s = d.get("seeds") or {"n_fell": int(d["metrics"]["fell"]), "n": 1,
                               "worst": d["metrics"], "median": d["metrics"]}
        t = d["timing"]
        ss = t["step_solve_seconds"]
        cpu = f"{1e3*t['step_cpu_seconds']['p99']:.2f}" if "step_cpu_seconds" in t else ""
        med = "" if s["n"] == 1 else f" ({s['median']['final_position_error']:.1e})"
        print(f"| {label} | {s['n_fell']}/{s['n']} | {s['worst']['final_position_error']:.1e}{med} | "
              f"{1e3*ss['median']:.2f} / {1e3*ss['p99']:.2f} / {1e3*ss['max']:.2f} | {cpu} | {1e3*t['control_period']:.0f} | "
              f"{t['step_iterations']['median']} / {t['step_iterations']['max']} | "
              f"{t['deadline_misses']} ({t.get('deadline_misses_waiting', 0)}) | "
              f"{t['fallback_steps']} of {t['steps']} ({t.get('approximate_steps', 0)}) |", flush=True)
        rows.append({
            "label": label, "fell": s["n_fell"], "runs": s["n"],
            "final_error_worst": s["worst"]["final_position_error"],
            "final_error_median": s["median"]["final_position_error"],
            "solve_median": ss["median"], "solve_p99": ss["p99"], "solve_max": ss["max"],
            "cpu_p99": t["step_cpu_seconds"]["p99"] if "step_cpu_seconds" in t else None,
            "period": t["control_period"],
            "iterations_median": t["step_iterations"]["median"],
            "iterations_max": t["step_iterations"]["max"],
            "deadline_misses": t["deadline_misses"],
            "deadline_misses_waiting": t.get("deadline_misses_waiting", 0),
            "fallback_steps": t["fallback_steps"], "steps": t["steps"],
            "approximate_steps": t.get("approximate_steps", 0),
        })
    if JSON_OUT:
        with open(JSON_OUT, "w") as f:
            json.dump(rows, f, indent=1)

main()
