"""The package as users meet it: the stubs, the docstrings, silence unless
verbose, the status enum, specs and their overrides, the examples."""

from __future__ import annotations

import ast
import inspect
import os
import subprocess
import sys
from pathlib import Path

import pytest

import wip
from wip import _wip
from conftest import EXAMPLES, PAPER, ROOT, SLOW, load_json

PACKAGE = Path(wip.__file__).parent


def stubs():
    """The stubs' functions and classes (each with its members), and constants."""
    tree = ast.parse((PACKAGE / "_wip.pyi").read_text())
    callables, members, constants = set(), {}, set()
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            callables.add(node.name)
        if isinstance(node, ast.ClassDef):
            members[node.name] = {n.name for n in node.body if isinstance(n, ast.FunctionDef)} - {"__init__"}
        if isinstance(node, ast.AnnAssign):
            constants.add(node.target.id)
    return callables, members, constants


def test_the_stubs_name_exactly_what_the_module_has():
    callables, members, constants = stubs()
    assert callables == {n for n in dir(_wip) if not n.startswith("_") and callable(getattr(_wip, n))}
    assert constants == {"__version__", "IPOPT_VERSION"}
    for cls, stubbed in members.items():
        assert stubbed == {n for n in dir(getattr(_wip, cls)) if not n.startswith("__")}, cls


def test_the_stubs_signatures_are_the_functions():
    tree = ast.parse((PACKAGE / "_wip.pyi").read_text())
    for node in tree.body:
        if not isinstance(node, ast.FunctionDef):
            continue
        actual = inspect.signature(getattr(_wip, node.name))
        args = node.args
        stubbed = [a.arg for a in args.posonlyargs + args.args] + [a.arg for a in args.kwonlyargs]
        assert stubbed == list(actual.parameters), node.name
        kw_only = [n for n, p in actual.parameters.items() if p.kind == p.KEYWORD_ONLY]
        assert [a.arg for a in args.kwonlyargs] == kw_only, node.name


def test_every_public_name_has_a_docstring_and_help_shows_the_signature():
    for name in wip.__all__:
        obj = getattr(wip, name)
        if callable(obj):
            assert (obj.__doc__ or "").strip(), name
    for cls in (wip.Plan, wip.Track, wip.Spec, wip.Model, wip.Replay):
        for member, value in vars(cls).items():
            if not member.startswith("_"):
                assert (getattr(value, "__doc__", None) or "").strip(), f"{cls.__name__}.{member}"
    assert str(inspect.signature(wip.plan)).startswith("(spec, *, model=None, init=None")
    assert ">>> " in wip.plan.__doc__


def test_nothing_is_printed_unless_verbose(capfd, paper_plan):
    wip.plan(PAPER)
    wip.track(paper_plan, EXAMPLES / "scenarios" / "push.json")
    assert capfd.readouterr() == ("", "")
    wip.plan(PAPER, verbose=True)
    out, err = capfd.readouterr()
    assert out == ""
    lines = err.splitlines()
    assert lines[0].startswith("iter   0  objective")
    assert lines[-1].startswith(f"{PAPER}: solved (explicit model, exact Hessian, init consistent)")


def test_status_is_an_enum_and_converged_is_exactly_solved():
    infeasible = wip.plan(EXAMPLES / "infeasible-tight-torque.json")
    assert infeasible.status == wip.Status.INFEASIBLE_PROBLEM_DETECTED
    assert not infeasible.converged and infeasible.message
    limited = wip.plan(SLOW, time_limit=0.5)
    assert limited.status == wip.Status.TIME_LIMIT and not limited.converged
    assert limited.status_text.startswith("time limit of 0.5 s")
    solved = wip.plan(PAPER)
    assert solved.status == wip.Status.SOLVED and solved.converged and solved.message == ""


def test_spec_reads_a_dict_text_and_path_alike():
    from_path = wip.Spec(PAPER)
    from_dict = wip.Spec(load_json(PAPER))
    from_text = wip.Spec(PAPER.read_text())
    assert from_path.to_dict() == from_dict.to_dict() == from_text.to_dict()
    assert (from_path.n_steps, from_path.h, from_path.duration) == (160, 0.05, 8.0)
    assert from_path.file == str(PAPER) and from_dict.file is None
    assert wip.plan(from_dict).objective == wip.plan(from_path).objective


def test_overrides_merge_into_the_spec():
    spec = wip.Spec(PAPER).with_overrides({"model": "implicit", "params": {"mb": 0.3}, "bounds": {"tau_max": 0.15}})
    assert spec.model == "implicit"
    assert spec.params["mb"] == 0.3 and spec.params["rw"] == wip.Spec(PAPER).params["rw"]
    assert spec.to_dict()["bounds"] == {"tau_max": 0.15, "v_max": 50, "alpha_max": 0.5}
    with pytest.raises(wip.SpecError) as raised:
        wip.Spec(PAPER).with_overrides({"bounds": {"tau_max": -1}})
    assert raised.value.path == "bounds.tau_max"


def run_example(name: str, *args: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "MPLBACKEND": "Agg"}
    return subprocess.run(
        [sys.executable, str(ROOT / "examples" / "python" / name), *args],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )


def test_the_paper_example_runs_in_about_twenty_lines(tmp_path):
    source = (ROOT / "examples" / "python" / "paper.py").read_text()
    code = [l for l in source.splitlines() if l.strip() and not l.lstrip().startswith("#")]
    assert len(code) <= 25, len(code)
    done = run_example("paper.py", str(tmp_path))
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "report.html").is_file()
    assert "explicit" in done.stdout and "implicit" in done.stdout


def test_the_sweep_example_runs(tmp_path):
    done = run_example("sweep.py", str(tmp_path), "--quick")
    assert done.returncode == 0, done.stderr
    rows = [l for l in done.stdout.splitlines() if l.strip()[:1].isdigit()]
    assert len(rows) >= 2


def test_more_starts_reach_a_lower_optimum_round_the_discs():
    spec = EXAMPLES / "obstacles-3-chords.json"
    one = wip.plan(spec, starts=1)
    several = wip.plan(spec, starts=3)
    assert one.converged and several.converged
    assert several.objective < one.objective * (1 - 1e-3)
