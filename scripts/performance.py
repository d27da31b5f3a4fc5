#!/usr/bin/env python3
"""docs/PERFORMANCE.md from the benchmarks' own output (Python 3 stdlib only).

    scripts/performance.py run OUT        run every bench target of the workspace
                                          and the nmpc table, collect their
                                          results into OUT/bench/performance.json
    scripts/performance.py render OUT     write docs/PERFORMANCE.md and
                                          docs/performance.json from it
    scripts/performance.py check          re-render docs/performance.json and
                                          compare with docs/PERFORMANCE.md

`make bench` runs `run` then `render`. Criterion's settings come from
CRITERION_ARGS (e.g. "--warm-up-time 0.5 --measurement-time 2"), passed to
every bench binary; the solve benches read WIP_BENCH_RUNS and the others of
their doc comments. Every table in the page names the command that produced
it and every setting that was not the default; the page's header names the
machine (from /proc/cpuinfo and /proc/meminfo when the run started) and the
commit measured.
"""
import glob
import json
import os
import platform
import re
import shlex
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DOC = os.path.join(ROOT, "docs", "PERFORMANCE.md")
DATA = os.path.join(ROOT, "docs", "performance.json")
# The bench targets (package, bench) that write their own JSON
# (`out/bench/<bench>.json`); every other bench target is a criterion bench.
OWN_JSON = {("wip-plan", "solve_table"), ("wip-plan", "linear_solvers"), ("wip-plan", "cpu_clock"),
            ("wip-plan", "free_time"),
            ("wip-plan", "multistart"),
            ("wip", "batch")}
ENV_SETTINGS = ["WIP_BENCH_MAX_STARTS", "WIP_BENCH_RUNS", "WIP_BENCH_ONLY", "WIP_BENCH_MUMPS_MAX_N", "WIP_BENCH_SHIFT"]


def machine():
    """CPU model, cores and memory of this machine, and the tree measured."""
    info = {"cpu": platform.processor() or platform.machine(), "logical_cores": os.cpu_count()}
    try:
        with open("/proc/cpuinfo") as f:
            text = f.read()
        models = [l.split(":", 1)[1].strip() for l in text.splitlines() if l.startswith("model name")]
        if models:
            info["cpu"] = models[0]
        info["logical_cores"] = text.count("\nprocessor") + text.startswith("processor")
        cores = {l.split(":", 1)[1].strip() for l in text.splitlines() if l.startswith("cpu cores")}
        if cores:
            info["cores_per_socket"] = int(cores.pop())
    except OSError:
        pass
    try:
        with open("/proc/meminfo") as f:
            kib = int(next(l for l in f if l.startswith("MemTotal")).split()[1])
        info["memory_gib"] = round(kib / 2**20, 1)
    except (OSError, StopIteration, ValueError):
        pass
    try:
        with open("/proc/loadavg") as f:
            info["load_average"] = f.read().split()[0]
    except OSError:
        pass
    info["kernel"] = platform.release()
    info["rustc"] = capture(["rustc", "--version"])
    info["ipopt"] = capture(["pkg-config", "--modversion", "ipopt"])
    commit = capture(["git", "-C", ROOT, "rev-parse", "--short", "HEAD"])
    dirty = capture(["git", "-C", ROOT, "status", "--porcelain", "--untracked-files=no"])
    info["commit"] = commit + (" with uncommitted changes" if dirty else "")
    return info


def capture(cmd):
    try:
        return subprocess.run(cmd, capture_output=True, text=True, check=False).stdout.strip()
    except OSError:
        return ""


def bench_targets():
    """(package, bench) for every bench target of the workspace, from cargo metadata."""
    meta = json.loads(capture(["cargo", "metadata", "--format-version", "1", "--no-deps",
                               "--manifest-path", os.path.join(ROOT, "Cargo.toml")]))
    return [(p["name"], t["name"]) for p in meta["packages"] for t in p["targets"]
            if "bench" in t["kind"]]


def criterion_since(target_dir, started):
    """Criterion's medians written since `started` (seconds since the epoch)."""
    rows = []
    for est_path in glob.glob(os.path.join(target_dir, "criterion", "**", "new", "estimates.json"),
                              recursive=True):
        if os.path.getmtime(est_path) < started:
            continue
        new = os.path.dirname(est_path)
        with open(est_path) as f:
            median = json.load(f)["median"]
        name = os.path.relpath(os.path.dirname(new), os.path.join(target_dir, "criterion"))
        bench_file = os.path.join(new, "benchmark.json")
        if os.path.exists(bench_file):
            with open(bench_file) as f:
                name = json.load(f).get("full_id", name)
        rows.append({"benchmark": name, "median_ns": median["point_estimate"],
                     "ci_low_ns": median["confidence_interval"]["lower_bound"],
                     "ci_high_ns": median["confidence_interval"]["upper_bound"]})
    return sorted(rows, key=lambda r: natural_key(r["benchmark"]))


def natural_key(name):
    """Sorts "N=40" before "N=160": digit runs compare as numbers."""
    return [(0, int(part), "") if part.isdigit() else (1, 0, part)
            for part in re.split(r"(\d+)", name)]


def env_prefix(names):
    return "".join(f"{n}={shlex.quote(os.environ[n])} " for n in names if os.environ.get(n))


def run(out):
    """Runs every bench and the nmpc table; saves OUT/bench/performance.json."""
    bench_dir = os.path.join(out, "bench")
    os.makedirs(bench_dir, exist_ok=True)
    target_dir = os.environ.get("CARGO_TARGET_DIR", os.path.join(ROOT, "target"))
    criterion_args = shlex.split(os.environ.get("CRITERION_ARGS", ""))
    data = {"machine": machine(), "criterion_args": " ".join(criterion_args), "tables": []}
    for package, bench in bench_targets():
        own = (package, bench) in OWN_JSON
        cmd = ["cargo", "bench", "-p", package, "--bench", bench]
        if not own and criterion_args:
            cmd += ["--"] + criterion_args
        shown = (env_prefix(ENV_SETTINGS) if own else "") + " ".join(map(shlex.quote, cmd))
        print(f"\n== {shown}", flush=True)
        started = time.time()
        subprocess.run(cmd, cwd=ROOT, check=True)
        if own:
            with open(os.path.join(ROOT, "out", "bench", f"{bench}.json")) as f:
                result = json.load(f)
            data["tables"].append({"kind": bench, "command": shown, "result": result})
        else:
            data["tables"].append({"kind": "criterion", "command": shown,
                                   "result": criterion_since(target_dir, started)})
    nmpc_json = os.path.join(bench_dir, "nmpc_table.json")
    cmd = ["python3", "scripts/nmpc-table.py", "--json", nmpc_json]
    shown = env_prefix(["NMPC_EXTRA"]) + " ".join(cmd[:2])
    print(f"\n== {shown}", flush=True)
    subprocess.run(cmd, cwd=ROOT, check=True)
    with open(nmpc_json) as f:
        data["tables"].append({"kind": "nmpc_table", "command": shown, "result": json.load(f)})
    path = os.path.join(bench_dir, "performance.json")
    with open(path, "w") as f:
        json.dump(data, f, indent=1)
    print(f"saved {path}")


# ---------------------------------------------------------------- rendering

def duration(ns):
    for unit, scale in (("s", 1e9), ("ms", 1e6), ("µs", 1e3)):
        if ns >= scale:
            return f"{ns / scale:.3g} {unit}"
    return f"{ns:.3g} ns"


def ms(seconds, digits=1):
    return "–" if seconds is None else f"{1e3 * seconds:.{digits}f}"


def table(header, rows):
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def render_criterion(result):
    rows = sorted(result, key=lambda r: natural_key(r["benchmark"]))
    return table(["benchmark", "median", "95 % interval of the median"],
                 [[r["benchmark"], duration(r["median_ns"]),
                   f"{duration(r['ci_low_ns'])} – {duration(r['ci_high_ns'])}"] for r in rows])


def render_solve_table(result):
    return table(["model", "Hessian", "init", "linear solver", "iterations", "median wall",
                  "in function evaluations", "objective", "status"],
                 [[r["model"], r["hessian"], r["init"], r["linear_solver"], r["iterations"],
                   f"{r['median_seconds']:.3f} s",
                   # The Riccati backend does not time its function evaluations apart.
                   "–" if r["function_share"] is None else f"{100 * r['function_share']:.1f} %",
                   f"{r['objective']:.8e}", r["status"]] for r in result])


def render_free_time(result):
    return table(["example", "model", "cross-model polish", "iterations", "objective",
                  "above the lowest", "time scale", "status"],
                 [[r["example"], r["model"], "on" if r["cross_model"] else "off",
                   r["iterations"], f"{r['objective']:.8e}", f"{r['gap_percent']:.3f} %",
                   f"{r['time_scale']:.5f}", r["status"]] for r in result])


def render_task(rows):
    return table(["model", "linear solver", "iterations", "objective", "ms / solve",
                  "ms / iteration", "factorisations", "solves", "ms in the built-in solver",
                  "ms in the rest"],
                 [[r["model"], r["linear_solver"], r["iterations"], f"{r['objective']:.10e}",
                   ms(r["median_seconds"]), ms(r["median_seconds"] / max(r["iterations"], 1), 2),
                   *((r["factorizations"], r["solves"]) if r["linear_solver"] == "builtin"
                     else ("–", "–")), ms(r["linear_solver_seconds"]),
                   ms(r["rest_seconds"])] for r in rows])


def render_linear_solvers(result):
    parts = []
    for key, title in (("paper_task", "Paper task"), ("obstacles_5", "examples/obstacles-5.json")):
        if key in result:
            rows = result[key]
            parts.append(f"{title}, default settings, median of {rows[0]['runs']} solves "
                         "(\"the rest\" is IPOPT's own work and the model's evaluations):\n\n"
                         + render_task(rows))
    if "horizon_sweep" in result:
        parts.append("Horizon sweep, explicit model, one solve each (growth: this row's "
                     "ms / iteration over the previous row's):\n\n" + table(
                         ["N", "h (s)", "linear solver", "iterations", "ms / iteration", "growth",
                          "rest ms / iteration", "ms / factorisation", "ms / solve",
                          "analysis ms"],
                         [[r["n"], r["h"], r["linear_solver"], r["iterations"],
                           ms(r["seconds_per_iteration"], 2),
                           "–" if r["growth"] is None else f"{r['growth']:.2f}×",
                           ms(r["rest_seconds_per_iteration"], 2),
                           ms(r["seconds_per_factorization"], 3), ms(r["seconds_per_solve"], 3),
                           ms(r["analysis_seconds"]) if r["linear_solver"] == "builtin" else "–"]
                          for r in result["horizon_sweep"]]))
    if "two_threads" in result:
        t = result["two_threads"]
        rounds = ", ".join(f"{r:.2f}" for r in t["round_ratios"])
        parts.append("Eight solves (both models, four times each, built-in solver) in two "
                     "threads against the same eight one after the other, rounds in "
                     "alternating order:\n\n" + table(
                         ["one after the other", "two threads", "median ratio", "rounds' ratios"],
                         [[f"{ms(t['serial_seconds'])} ms", f"{ms(t['parallel_seconds'])} ms",
                           f"{t['ratio']:.2f}", rounds]]))
    return "\n\n".join(parts)


def render_batch(r):
    def mib(kib):
        return "–" if kib is None else f"{kib / 1024:.1f} MiB"

    def cores(c):
        return "–" if c is None else f"{c:.2f}"
    rows = [
        [f"{r['plan_jobs']} plan jobs ({r['plan_converged']} converged), `--jobs 1`",
         f"{r['plan_seconds_jobs1']:.2f} s", cores(r["plan_cores_jobs1"]), "–"],
        [f"{r['plan_jobs']} plan jobs, `--jobs 2`", f"{r['plan_seconds_jobs2']:.2f} s",
         cores(r["plan_cores_jobs2"]), "–"],
        [f"{r['track_runs_small']} closed-loop runs, `--jobs 2`",
         f"{r['track_seconds_small']:.2f} s", "–", mib(r["track_peak_kib_small"])],
        [f"{r['track_runs']} closed-loop runs, `--jobs 2`", f"{r['track_seconds']:.2f} s", "–",
         mib(r["track_peak_kib"])],
    ]
    best = max(r["plan_job_seconds_sum"] / 2, r["plan_job_seconds_longest"])
    return (table(["batch", "wall", "cores used", "peak memory"], rows)
            + f"\n\nPlan throughput ratio (`--jobs 1` over `--jobs 2`): "
            f"{r['plan_throughput_ratio']:.2f}; the jobs' own times add up to "
            f"{r['plan_job_seconds_sum']:.2f} s with the longest {r['plan_job_seconds_longest']:.2f} s, "
            f"so two threads can at best take {best:.2f} s.")


def render_cpu_clock(r):
    rows = [["C library's `getrusage` (a program that does not opt in)",
             f"{1e3 * r['libc_median_seconds']:.2f} ms"],
            ["the solving thread's clock (`wip` opts in)", f"{1e3 * r['thread_median_seconds']:.2f} ms"]]
    same = "bit-identical" if r["plans_identical"] else "different"
    return (table(["IPOPT's CPU clock", "median solve"], rows)
            + f"\n\nThread clock over libc: {r['ratio_median_of_rounds']:.3f} (median of the rounds' "
            f"ratios); the plans of both clocks are {same}.")


def render_multistart(r):
    rows = [[x["layout"], x["model"], f"{x['one_ms']:.1f}", f"{x['multi_ms']:.1f}",
             f"{x['ratio']:.2f}", f"{x['work']:.2f}", f"{x['one_objective']:.6e}",
             f"{x['multi_objective']:.6e}",
             f"{100 * (1 - x['multi_objective'] / x['one_objective']):.2f} %",
             f"{x['best_objective']:.6e} (start {x['best_winner']} of {x['best_starts']})"]
            for x in r["rows"]]
    return (table(["layout", "model", "one solve ms", f"{r['starts']} starts ms", "ratio",
                   "work", "one solve's objective", "multi-start's", "lower",
                   "best of more starts"], rows)
            + f"\n\nWall-time ratio on {r['threads']} threads: median {r['median_ratio']:.2f}, "
            f"largest {r['largest_ratio']:.2f} (target ≤ 2.5). `work` is the starts' summed "
            "solve times over the one solve's: on two free cores the ratio comes near half of it.")


def render_nmpc_table(rows):
    return table(["scenario", "fell", "final error worst (median) m",
                  "step solve median / p99 / max ms", "CPU p99 ms", "period ms",
                  "iterations median / max", "deadline misses (waiting for a core)",
                  "fallback steps (of them stopped iterates applied)"],
                 [[r["label"], f"{r['fell']}/{r['runs']}",
                   f"{r['final_error_worst']:.1e}" + ("" if r["runs"] == 1 else
                                                      f" ({r['final_error_median']:.1e})"),
                   f"{ms(r['solve_median'], 2)} / {ms(r['solve_p99'], 2)} / {ms(r['solve_max'], 2)}",
                   ms(r["cpu_p99"], 2), ms(r["period"], 0),
                   f"{r['iterations_median']} / {r['iterations_max']}",
                   f"{r['deadline_misses']} ({r['deadline_misses_waiting']})",
                   f"{r['fallback_steps']} of {r['steps']} ({r['approximate_steps']})"]
                  if "error" not in r else [r["label"], "error: " + r["error"]] + [""] * 7
                  for r in rows])


SECTIONS = {
    "solve_table": ("Planning the paper's task: model × Hessian × initial guess × linear solver",
                    "`examples/paper-4-waypoints.json` (N = 160, h = 0.05 s), median wall time "
                    "of the solves.", render_solve_table),
    "free_time": ("Free final time with either model",
                  "The shipped free-time examples, each model on its own and with "
                  "`\"solver\": {\"cross_model\": true}`; one solve a row (iterations and "
                  "objectives do not move with the load), the gap to the lowest objective "
                  "of the example's rows.", render_free_time),
    "linear_solvers": ("The built-in linear solver against MUMPS",
                       "IPOPT's KKT systems solved by `ipopt-kkt` or by MUMPS, in one run so "
                       "that the ratios compare like with like.", render_linear_solvers),
    "batch": ("Batches", "`wip batch` on the release binary: 40 plan jobs (the converging "
              "examples, waypoints moved by up to 5 cm), then closed-loop runs (`tvlqr-dob`, "
              "every shipped scenario × seeds).", render_batch),
    "multistart": ("Multi-start over homotopy classes",
                   "`search.starts` at its default on the obstacle examples against one "
                   "solve, two threads, pairs run in alternating order.", render_multistart),
    "cpu_clock": ("IPOPT's CPU clock",
                  "The paper task solved in child processes that alternate between the two "
                  "clocks IPOPT's timing calls can read, so that a change in load hits both.",
                  render_cpu_clock),
    "nmpc_table": ("Nonlinear MPC in closed loop",
                   "`wip track` with `\"controller\": \"nmpc\"` on "
                   "`crates/wip-track/tests/data/paper-plan.json`, each row a scenario at "
                   "nmpc's default settings but what the label says, seeds on one thread "
                   "(one control loop on one core). Solve times are wall-clock; CPU p99 is "
                   "the solving thread's own clock.", render_nmpc_table),
}


def render(data):
    m = data["machine"]
    cores = f"{m['logical_cores']} logical cores"
    if "cores_per_socket" in m:
        cores += f" ({m['cores_per_socket']} per socket)"
    lines = [
        "# Performance",
        "",
        "Generated by `make bench` (`scripts/performance.py`) from the benchmarks' own output; "
        "do not edit by hand: run `make bench` again.",
        "",
        f"- Machine: {m['cpu']}, {cores}"
        + (f", {m['memory_gib']} GiB of memory" if "memory_gib" in m else "")
        + f"; Linux {m['kernel']}; {m['rustc']}; IPOPT {m['ipopt'] or 'unknown'}.",
        f"- Commit measured: {m['commit']}."
        + (f" Load average when the run started: {m['load_average']} (other work shares the "
           "machine)." if "load_average" in m else ""),
        "- Release build. Times are wall-clock on that machine as it was during the run: "
        "on a shared machine they move between runs, the counts (iterations, "
        "factorisations, falls, errors) do not.",
    ]
    if data["criterion_args"]:
        lines.append(f"- Criterion settings: `{data['criterion_args']}` (shorter than "
                     "criterion's defaults, so each estimate rests on fewer samples).")
    # A benchmark belongs to the first command that reported it: an estimate
    # written just before a command started may be collected again by it.
    seen = set()
    criterion = []
    for t in data["tables"]:
        if t["kind"] == "criterion":
            rows = [r for r in t["result"] if r["benchmark"] not in seen]
            seen.update(r["benchmark"] for r in rows)
            if rows:
                criterion.append(dict(t, result=rows))
    if criterion:
        lines += ["", "## Criterion benchmarks", ""]
        for t in criterion:
            lines += [f"`{t['command']}`", "", render_criterion(t["result"]), ""]
        lines.pop()
    for t in data["tables"]:
        if t["kind"] in SECTIONS:
            title, intro, fn = SECTIONS[t["kind"]]
            lines += ["", f"## {title}", "", f"`{t['command']}`", "", intro, "", fn(t["result"])]
    return "\n".join(lines) + "\n"


def main():
    if len(sys.argv) < 2 or sys.argv[1] not in ("run", "render", "check"):
        sys.exit(__doc__)
    mode = sys.argv[1]
    out = sys.argv[2] if len(sys.argv) > 2 else "out"
    if mode == "run":
        run(out)
    elif mode == "render":
        with open(os.path.join(out, "bench", "performance.json")) as f:
            data = json.load(f)
        with open(DATA, "w") as f:
            json.dump(data, f, indent=1)
            f.write("\n")
        with open(DOC, "w") as f:
            f.write(render(data))
        print(f"wrote {os.path.relpath(DOC, ROOT)} and {os.path.relpath(DATA, ROOT)}")
    else:
        with open(DATA) as f:
            expected = render(json.load(f))
        with open(DOC) as f:
            if f.read() != expected:
                sys.exit("docs/PERFORMANCE.md is not what scripts/performance.py renders from "
                         "docs/performance.json: run `make bench` (or `scripts/performance.py "
                         "render OUT`), never edit it by hand")
        print("docs/PERFORMANCE.md matches docs/performance.json")


if __name__ == "__main__":
    main()
