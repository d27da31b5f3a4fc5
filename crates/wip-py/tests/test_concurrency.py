"""Long calls release the GIL, and Ctrl-C stops them within 0.5 s.

The checks do not depend on the machine's load: a solve that held the GIL
would keep every other Python thread still, and two solves that held it
would run one after the other, whatever the load.
"""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import threading
import time

import pytest

import wip
from conftest import EXAMPLES, PAPER, ROOT, SLOW

#: Ctrl-C must stop a call within this (s).
INTERRUPT_LATENCY = 0.5


@pytest.fixture(autouse=True)
def ctrl_c_raises_keyboard_interrupt():
    """Python's own SIGINT handler, as a terminal's Python has it: a process
    started in the background of a shell without job control (CI) inherits
    SIGINT ignored, and Python then installs no handler."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)


def test_other_python_threads_run_during_a_solve():
    ticks = []
    stop = threading.Event()

    def ticker():
        while not stop.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.002)

    thread = threading.Thread(target=ticker)
    thread.start()
    try:
        started = time.perf_counter()
        plan = wip.plan(EXAMPLES / "min-time.json")
        ended = time.perf_counter()
    finally:
        stop.set()
        thread.join()
    assert plan.converged
    during = [t for t in ticks if started < t < ended]
    # The solve took `solve_seconds`; a held GIL would have let no tick in.
    assert len(during) >= 10, f"{len(during)} ticks in {ended - started:.3f} s"


class Lines:
    """A `sys.stderr` that notes when each thread wrote each line."""

    def __init__(self) -> None:
        self.lines = []

    def write(self, text: str) -> int:
        self.lines.append((time.perf_counter(), threading.get_ident(), text))
        return len(text)

    def flush(self) -> None:
        pass


def test_two_threads_solve_at_once(monkeypatch):
    spec = wip.Spec(EXAMPLES / "min-time.json")
    plans, idents = {}, {}
    lines = Lines()
    monkeypatch.setattr(sys, "stderr", lines)

    def solve(name):
        idents[name] = threading.get_ident()
        plans[name] = wip.plan(spec, verbose=True)

    threads = [threading.Thread(target=solve, args=(name,)) for name in ("a", "b")]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    monkeypatch.undo()
    # The same bits from either thread.
    assert plans["a"].states.tobytes() == plans["b"].states.tobytes()
    # Each solve's iterations, as its thread printed them (within 20 ms of
    # each): solved one after the other (a lock, a held GIL) the two spans
    # would not overlap; at once, they do, whatever the machine's load.
    spans = []
    for name in ("a", "b"):
        times = [t for t, ident, text in lines.lines if ident == idents[name] and text.startswith("iter")]
        assert len(times) == plans[name].iterations + 1
        spans.append((times[0], times[-1]))
    (a0, a1), (b0, b1) = spans
    overlap = min(a1, b1) - max(a0, b0)
    assert overlap > 0.5 * min(a1 - a0, b1 - b0), spans


def interrupt_main_after(seconds: float) -> dict:
    """Send SIGINT to this process's main thread after `seconds`; the time it was sent."""
    sent = {}

    def fire():
        sent["at"] = time.perf_counter()
        signal.pthread_kill(threading.main_thread().ident, signal.SIGINT)

    timer = threading.Timer(seconds, fire)
    timer.start()
    sent["timer"] = timer
    return sent


def test_ctrl_c_stops_a_solve_within_half_a_second_with_its_last_iterate():
    spec = wip.Spec(SLOW)
    sent = interrupt_main_after(0.3)
    with pytest.raises(KeyboardInterrupt) as raised:
        wip.plan(spec)
    latency = time.perf_counter() - sent["at"]
    assert latency < INTERRUPT_LATENCY, f"{latency:.3f} s"
    plan = raised.value.plan
    assert plan.status == wip.Status.INTERRUPTED and not plan.converged
    assert plan.states.shape == (spec.n_steps + 1, 9)


def test_ctrl_c_returns_from_a_tracking_run_within_half_a_second(paper_plan):
    # Four nmpc runs on one thread: seconds. The run under way finishes
    # unseen (docs/PYTHON.md), so it is kept short.
    sent = interrupt_main_after(0.3)
    with pytest.raises(KeyboardInterrupt):
        wip.track(paper_plan, EXAMPLES / "scenarios" / "nmpc-two-pushes-late.json", seeds=4, threads=1)
    assert time.perf_counter() - sent["at"] < INTERRUPT_LATENCY


def test_ctrl_c_in_a_tracking_study_runs_no_further_seeds(paper_plan):
    # 20000 tvlqr runs on one thread take many seconds; after Ctrl-C the
    # worker ends its run under way (milliseconds) and starts no other, so
    # the process uses no CPU to speak of while this thread sleeps.
    sent = interrupt_main_after(0.3)
    with pytest.raises(KeyboardInterrupt):
        wip.track(paper_plan, EXAMPLES / "scenarios" / "noise.json", controller="tvlqr",
                  seeds=20000, threads=1)
    assert time.perf_counter() - sent["at"] < INTERRUPT_LATENCY
    time.sleep(0.2)  # the run under way ends
    cpu = time.process_time()
    time.sleep(1.0)
    assert time.process_time() - cpu < 0.3, "the seeds ran on after Ctrl-C"


def test_ctrl_c_stops_a_batch_within_half_a_second_keeping_the_finished_jobs(tmp_path):
    (tmp_path / "slow.json").write_text(json.dumps(SLOW))
    jobs = [
        {"kind": "plan", "output": "quick", "spec": str(PAPER)},
        {"kind": "plan", "output": "slow", "spec": str(tmp_path / "slow.json")},
    ]
    out = tmp_path / "out"
    sent = interrupt_main_after(1.5)
    with pytest.raises(KeyboardInterrupt):
        wip.batch(jobs, jobs=2, out_dir=out)
    assert time.perf_counter() - sent["at"] < INTERRUPT_LATENCY
    assert (out / "quick.plan.json").is_file() and (out / "quick.job.json").is_file()
    assert not (out / "slow.plan.json").exists()


def test_ctrl_c_in_a_script_raises_keyboard_interrupt_at_once(tmp_path):
    """A real SIGINT to a Python process solving, as Ctrl-C in a terminal sends it."""
    (tmp_path / "slow.json").write_text(json.dumps(SLOW))
    script = (
        "import signal, sys, time, wip\n"
        "signal.signal(signal.SIGINT, signal.default_int_handler)\n"
        "print('solving', flush=True)\n"
        "try:\n"
        f"    wip.plan({str(tmp_path / 'slow.json')!r})\n"
        "except KeyboardInterrupt as e:\n"
        "    print(time.monotonic(), e.plan.status.name, flush=True)\n"
    )
    child = subprocess.Popen(
        [sys.executable, "-c", script], stdout=subprocess.PIPE, text=True, cwd=ROOT
    )
    try:
        assert child.stdout.readline().strip() == "solving"
        time.sleep(0.5)
        sent = time.monotonic()
        child.send_signal(signal.SIGINT)
        caught, status = child.stdout.readline().split()
        assert child.wait(timeout=10) == 0
    finally:
        child.kill()
    assert float(caught) - sent < INTERRUPT_LATENCY
    assert status == "INTERRUPTED"


def plan_objective_into(queue) -> None:
    queue.put(wip.plan(PAPER).objective)


def test_a_forked_child_plans_without_its_parents_worker_threads(paper_plan):
    import multiprocessing

    wip.plan(PAPER)  # this process has an idle worker now
    fork = multiprocessing.get_context("fork")
    queue = fork.Queue()
    child = fork.Process(target=plan_objective_into, args=(queue,))
    child.start()
    child.join(timeout=120)
    if child.is_alive():
        child.kill()
        pytest.fail("the child hung waiting for a worker thread it does not have")
    assert child.exitcode == 0
    assert queue.get(timeout=5) == paper_plan.objective
