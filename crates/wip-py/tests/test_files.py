"""Files: what Python saves is what the command writes, and what Python loads
is what the command reads."""

from __future__ import annotations

import json
import math

import numpy as np

import wip
from conftest import EXAMPLES, PAPER, PUSH, TIMING_FIELDS, bits, load_json


def without_timing_lines(text: str) -> str:
    return "\n".join(l for l in text.splitlines() if not l.strip().startswith(tuple(f'"{f}"' for f in TIMING_FIELDS)))


def test_save_writes_the_commands_plan_byte_for_byte(cli, paper_plan, paper_file, tmp_path):
    paper_plan.save(tmp_path / "nested" / "plan.json")
    mine = (tmp_path / "nested" / "plan.json").read_text()
    assert without_timing_lines(mine) == without_timing_lines(paper_file.read_text())
    assert mine == paper_plan.to_json()


def test_to_csv_is_the_commands_csv(cli, paper_plan, tmp_path):
    csv = tmp_path / "plan.csv"
    cli.run("plan", PAPER, "-q", "-o", tmp_path / "plan.json", "--csv", csv)
    assert paper_plan.to_csv() == csv.read_text()


def test_load_plan_reads_what_the_command_reads(cli, paper_file):
    # With one plant step per plan step, the command's reference is the plan's
    # states as it read them.
    expected = load_json(cli.track(paper_file, PUSH, "reference"))
    plan = wip.load_plan(paper_file)
    assert bits(plan.states) == bits(expected["reference"])
    assert plan.status == wip.Status.SOLVED and plan.n_steps == 160


def test_load_plan_keeps_every_field(paper_file):
    written = load_json(paper_file)
    loaded = json.loads(wip.load_plan(paper_file).to_json())
    assert loaded.keys() == written.keys()

    def same(a, b, where):
        if isinstance(a, dict):
            assert a.keys() == b.keys(), where
            for k in a:
                same(a[k], b[k], f"{where}.{k}")
        elif isinstance(a, list):
            assert len(a) == len(b), where
            for i, (x, y) in enumerate(zip(a, b)):
                same(x, y, f"{where}[{i}]")
        elif isinstance(a, float) and isinstance(b, float):
            # The libraries' JSON reader (serde_json without its
            # `float_roundtrip` feature) may land a long number a unit or two
            # in the last place away, as the command reads it (docs/PYTHON.md).
            assert math.isclose(a, b, rel_tol=1e-15, abs_tol=0), (where, a, b)
        else:
            assert a == b, where

    same(loaded, written, "plan")


def test_the_command_reads_what_python_saved(cli, paper_plan, tmp_path):
    saved = tmp_path / "from-python.json"
    paper_plan.save(saved)
    out = tmp_path / "replay.json"
    cli.run("replay", saved, "-o", out)
    expected = load_json(out)
    assert bits(wip.replay(wip.load_plan(saved)).states) == bits(expected["states"])
    track = load_json(cli.track(saved, PUSH, "from-python"))
    assert json.loads(wip.track(saved, PUSH).to_json()) == track


def test_track_save_writes_the_commands_document(cli, paper_file, tmp_path):
    written = cli.track(paper_file, PUSH, "push-saved", "--csv", tmp_path / "push.csv")
    run = wip.track(paper_file, PUSH)
    run.save(tmp_path / "push.track.json")
    assert (tmp_path / "push.track.json").read_text() == written.read_text()
    assert run.to_csv() == (tmp_path / "push.csv").read_text()


def test_load_track_reads_the_commands_track(cli, paper_file):
    written = cli.track(paper_file, EXAMPLES / "scenarios" / "noise.json", "noise-read", "--seeds", "3")
    run = wip.load_track(written)
    doc = load_json(written)
    assert run.controller == doc["controller"] and run.seed == doc["seed"]
    assert run.seeds.keys() == doc["seeds"].keys() and run.seed_metrics is None
    assert run.states.shape == (len(doc["t"]), 9)
    # Read as the command reads it (docs/PYTHON.md: a unit or two in the last place).
    np.testing.assert_array_max_ulp(run.states, np.array(doc["states"]), maxulp=2)


def test_report_is_the_commands_report(cli, paper_file, tmp_path):
    track = cli.track(paper_file, PUSH, "push-report")
    html = tmp_path / "report.html"
    cli.run("report", paper_file, "--track", track, "-q", "-o", html)
    assert wip.report(paper_file, [track]) == html.read_text()
    written = wip.report(wip.load_plan(paper_file), [wip.load_track(track)], tmp_path / "r" / "py.html")
    assert written == str(tmp_path / "r" / "py.html")
    assert (tmp_path / "r" / "py.html").read_text() == html.read_text()
