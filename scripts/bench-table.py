#!/usr/bin/env python3
"""Collect criterion's medians (target/criterion/**/new/estimates.json) into a
table on stdout and JSON at OUT/bench/criterion.json. Usage: bench-table.py OUT"""
import json, os, sys

out = sys.argv[1] if len(sys.argv) > 1 else "out"
root = os.path.join("target", "criterion")
rows = []
for dirpath, _, files in os.walk(root):
    if os.path.basename(dirpath) == "new" and "estimates.json" in files:
        with open(os.path.join(dirpath, "estimates.json")) as f:
            est = json.load(f)
        bench_file = os.path.join(dirpath, "benchmark.json")
        name = os.path.relpath(os.path.dirname(dirpath), root)
        if os.path.exists(bench_file):
            with open(bench_file) as f:
                name = json.load(f).get("full_id", name)
        med = est["median"]
        rows.append({"benchmark": name, "median_ns": med["point_estimate"],
                     "ci_low_ns": med["confidence_interval"]["lower_bound"],
                     "ci_high_ns": med["confidence_interval"]["upper_bound"]})
rows.sort(key=lambda r: r["benchmark"])

def fmt(ns):
    for unit, scale in (("s", 1e9), ("ms", 1e6), ("µs", 1e3)):
        if ns >= scale:
            return f"{ns / scale:.3f} {unit}"
    return f"{ns:.1f} ns"

width = max([len(r["benchmark"]) for r in rows] + [9])
print(f"{'benchmark':<{width}}  {'median':>12}  {'95% CI':>27}")
for r in rows:
    print(f"{r['benchmark']:<{width}}  {fmt(r['median_ns']):>12}  {fmt(r['ci_low_ns']):>12} – {fmt(r['ci_high_ns']):>12}")
os.makedirs(os.path.join(out, "bench"), exist_ok=True)
path = os.path.join(out, "bench", "criterion.json")
with open(path, "w") as f:
    json.dump(rows, f, indent=2)
print(f"saved {path}")
