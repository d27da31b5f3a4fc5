"""The Python call's overhead over the Rust solve, for the paper's task.

    .venv/bin/python crates/wip-py/benches/overhead.py [--repeats N]   (make bench runs it)

Times `wip.plan(spec)` (the spec read once, and from its path) against the
same solve by the Rust library alone on the calling thread
(`wip._wip.solve_seconds_in_rust`: no worker thread, no arrays, no Python
objects), interleaved so that the machine's load falls on both alike. It
reports the medians of the wall time and of the process's CPU time (all its
threads) and the overhead of each (target: at most 5 %). On a loaded machine
the wall time also holds the scheduler's delays in handing the solve to the
worker thread and back; the CPU time does not. Then two threads planning at
once against the same two plans one after the other.
"""
import argparse
import statistics
import threading
import time

import wip
from wip import _wip

SPEC = "examples/paper-4-waypoints.json"


def timed(call):
    """Wall and CPU seconds of `call()`."""
    wall, cpu = time.perf_counter(), time.process_time()
    call()
    return time.perf_counter() - wall, time.process_time() - cpu


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=40)
    args = parser.parse_args()
    spec = wip.Spec(SPEC)
    wip.plan(spec)  # the worker thread, the allocator and the caches warm
    runs = {"Rust library alone": [], "wip.plan(Spec)": [], "wip.plan(path)": []}
    calls = {
        "Rust library alone": lambda: _wip.solve_seconds_in_rust(spec, 1),
        "wip.plan(Spec)": lambda: wip.plan(spec),
        "wip.plan(path)": lambda: wip.plan(SPEC),
    }
    for _ in range(args.repeats):
        for name, call in calls.items():
            runs[name].append(timed(call))
    median = statistics.median
    base_wall = median(w for w, _ in runs["Rust library alone"])
    base_cpu = median(c for _, c in runs["Rust library alone"])
    print(f"paper task, medians of {args.repeats} interleaved solves each:")
    print(f"  {'':<20} {'wall (ms)':>10} {'overhead':>9} {'CPU (ms)':>10} {'overhead':>9}")
    for name, times in runs.items():
        wall, cpu = median(w for w, _ in times), median(c for _, c in times)
        print(f"  {name:<20} {1e3 * wall:10.2f} {100 * (wall / base_wall - 1):+8.2f}% "
              f"{1e3 * cpu:10.2f} {100 * (cpu / base_cpu - 1):+8.2f}%")
    wall = median(w for w, _ in runs["wip.plan(Spec)"]) / base_wall - 1
    print(f"target, wall-time overhead of wip.plan at most 5 %: {'met' if wall <= 0.05 else 'NOT met'} ({100 * wall:+.2f} %)")

    heavy = wip.Spec("examples/min-time.json")
    serial, _ = timed(lambda: (wip.plan(heavy), wip.plan(heavy)))
    threads = [threading.Thread(target=wip.plan, args=(heavy,)) for _ in range(2)]
    parallel, _ = timed(lambda: ([t.start() for t in threads], [t.join() for t in threads]))
    print(f"two min-time plans: {serial:.3f} s one after the other, {parallel:.3f} s on two threads "
          f"({serial / parallel:.2f}x)")


if __name__ == "__main__":
    main()
