"""Every error class of the libraries raises its exception, with the field
path, the line and column and the file where the error has them, and the
message the ``wip`` command prints."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import wip
from conftest import EXAMPLES, PAPER, PUSH, load_json


def paper_dict():
    return load_json(PAPER)


def write(path: Path, doc) -> Path:
    path.write_text(json.dumps(doc, indent=2) if not isinstance(doc, str) else doc)
    return path


def cli_message(cli, *args) -> str:
    """What the command prints for bad input, without its `error: `; it exits 2."""
    done = cli.run(*args, check=False)
    assert done.returncode == 2, done.stderr
    line = done.stderr.strip().splitlines()[0]
    assert line.startswith("error: ")
    return line[len("error: ") :]


def set_path(doc, path, value):
    """`doc` with the field at `path` (a list of keys and indices) set."""
    target = doc
    for key in path[:-1]:
        target = target[key]
    target[path[-1]] = value
    return doc


SPEC_CASES = [
    # (what is changed, the value, the field path the error names)
    (["waypoints", 1, "t"], -1, "waypoints[1].t"),
    (["bounds", "tau_maxx"], 1, "bounds.tau_maxx"),
    (["params"], {"mb": -1}, "params.mb"),
    (["h"], "0.05", "h"),
    (["solver", "tol"], -1, "solver.tol"),
    (["model"], "semi-implicit", "model"),
]


@pytest.mark.parametrize("change, value, field", SPEC_CASES)
def test_spec_file_errors_name_the_field_line_and_file_as_the_command_does(cli, tmp_path, change, value, field):
    spec = write(tmp_path / "bad.json", set_path(paper_dict(), change, value))
    with pytest.raises(wip.SpecError) as raised:
        wip.plan(spec)
    e = raised.value
    assert e.path == field
    assert e.file == str(spec)
    assert str(e) == e.message == cli_message(cli, "plan", spec, "-q", "-o", tmp_path / "out.json")
    # The line and column are those of the field in the file.
    line = spec.read_text().splitlines()[e.line - 1]
    assert f'"{field.split(".")[-1].split("[")[0]}"' in line or str(value) in line


@pytest.mark.parametrize("change, value, field", SPEC_CASES)
def test_spec_dict_errors_name_the_field(change, value, field):
    with pytest.raises(wip.SpecError) as raised:
        wip.Spec(set_path(paper_dict(), change, value))
    e = raised.value
    assert e.path == field
    assert (e.line, e.column, e.file) == (None, None, None)
    assert str(e).startswith(f"field `{field}`: ")


def test_spec_text_errors_have_the_texts_line_and_column():
    text = json.dumps(set_path(paper_dict(), ["waypoints", 1, "t"], -1), indent=2)
    with pytest.raises(wip.SpecError) as raised:
        wip.Spec(text)
    e = raised.value
    assert e.path == "waypoints[1].t"
    assert '"t": -1' in text.splitlines()[e.line - 1]
    assert e.file is None


def test_malformed_json_is_a_spec_error_at_its_line(cli, tmp_path):
    spec = write(tmp_path / "broken.json", '{"h": 0.05,\n "start": {"x": 1,, }}')
    with pytest.raises(wip.SpecError) as raised:
        wip.Spec(spec)
    assert (raised.value.line, raised.value.column) == (2, 19)
    assert str(raised.value) == cli_message(cli, "plan", spec, "-q")


def test_a_non_finite_number_in_a_dict_names_its_field():
    with pytest.raises(wip.SpecError) as raised:
        wip.Spec(set_path(paper_dict(), ["waypoints", 0, "x"], np.nan))
    assert raised.value.path == "waypoints[0].x"


def test_an_unreachable_waypoint_is_a_spec_error_with_the_commands_message(cli):
    spec = EXAMPLES / "unreachable.json"
    with pytest.raises(wip.SpecError) as raised:
        wip.plan(spec)
    assert str(raised.value) == cli_message(cli, "plan", spec, "-q")
    assert raised.value.file == str(spec)


def test_an_ipopt_option_it_rejects_names_the_option():
    doc = set_path(paper_dict(), ["solver", "options"], {"bogus_option": 1})
    with pytest.raises(wip.SpecError) as raised:
        wip.plan(doc)
    assert raised.value.path == "solver.options.bogus_option"


def test_a_missing_file_is_file_not_found(tmp_path):
    missing = tmp_path / "missing.json"
    for call in (wip.Spec, wip.plan, wip.load_plan, wip.load_track, wip.replay):
        with pytest.raises(FileNotFoundError) as raised:
            call(missing)
        assert raised.value.filename == str(missing)


def test_a_corrupt_plan_is_a_document_error_as_the_command_reports_it(cli, paper_file, tmp_path):
    doc = load_json(paper_file)
    doc["states"][3] = [1, 2]
    bad = write(tmp_path / "bad.plan.json", doc)
    with pytest.raises(wip.DocumentError) as raised:
        wip.load_plan(bad)
    e = raised.value
    assert (e.path, e.file) == ("states[3]", str(bad))
    # The reader finds the row short at its end.
    lines = bad.read_text().splitlines()
    assert lines[e.line - 1].strip().startswith("]") and lines[e.line - 2].strip() == "2"
    assert str(e) == cli_message(cli, "replay", bad)


def test_a_corrupt_track_is_a_document_error(tmp_path):
    bad = write(tmp_path / "bad.track.json", {"format": "wip-track/1", "h": "x"})
    with pytest.raises(wip.DocumentError) as raised:
        wip.load_track(bad)
    assert raised.value.file == str(bad)


@pytest.mark.parametrize(
    "scenario, field",
    [
        ({"pushes": [{"t": -1, "d_valpha": 1}]}, "pushes[0].t"),
        ({"pushes": [{"t": 100, "d_valpha": 1}]}, "pushes[0].t"),
        ({"pushes": [{"t": 1, "d_valphax": 1}]}, "pushes[0].d_valphax"),
        ({"substeps": 10**9}, "substeps"),
        ({"controller": "pid"}, "controller"),
    ],
)
def test_scenario_errors_name_the_field_in_a_file_a_dict_and_text(cli, paper_file, tmp_path, scenario, field):
    file = write(tmp_path / "bad-scenario.json", scenario)
    with pytest.raises(wip.ScenarioError) as from_file:
        wip.track(paper_file, file)
    assert (from_file.value.path, from_file.value.file) == (field, str(file))
    assert str(from_file.value) == cli_message(cli, "track", paper_file, "--scenario", file, "-q")
    with pytest.raises(wip.ScenarioError) as from_dict:
        wip.track(paper_file, scenario)
    assert from_dict.value.path == field
    assert from_dict.value.line is None and " at line " not in str(from_dict.value)
    with pytest.raises(wip.ScenarioError) as from_text:
        wip.track(paper_file, json.dumps(scenario, indent=2))
    assert from_text.value.path == field


def test_a_scenario_error_from_the_parser_has_the_files_line(paper_file, tmp_path):
    file = write(tmp_path / "typo.json", '{\n  "pushes": [\n    {"t": 1, "d_valphax": 1}\n  ]\n}')
    with pytest.raises(wip.ScenarioError) as raised:
        wip.track(paper_file, file)
    assert raised.value.line == 3


def test_robot_parameters_that_no_robot_has_name_the_parameter(cli, tmp_path):
    for params, name in (({"mb": -1}, "mb"), ({"mbb": 1}, "mbb"), ({"rw": "big"}, "rw"), ({"IByy": np.inf}, "IByy")):
        with pytest.raises(wip.ParamsError) as raised:
            wip.Model(params)
        assert raised.value.path == name
        assert raised.value.line is None
    file = write(tmp_path / "robot.json", '{\n  "mb": 0.3,\n  "mbb": 1\n}')
    with pytest.raises(wip.ParamsError) as raised:
        wip.lqr_paper(file)
    assert (raised.value.file, raised.value.line) == (str(file), 3)


def test_a_warm_start_that_does_not_fit_is_a_warm_start_error(tmp_path):
    short = wip.plan(EXAMPLES / "straight-run.json")
    with pytest.raises(wip.WarmStartError) as from_object:
        wip.plan(PAPER, init=short)
    assert (from_object.value.path, from_object.value.file) == ("init", None)
    short.save(tmp_path / "short.json")
    with pytest.raises(wip.WarmStartError) as from_file:
        wip.plan(PAPER, init=tmp_path / "short.json")
    assert from_file.value.file == str(tmp_path / "short.json")


def test_a_time_limit_reached_before_the_first_iterate_is_a_solver_error():
    with pytest.raises(wip.SolverError):
        wip.plan(PAPER, time_limit=1e-9)


def test_a_plan_over_the_address_space_limit_is_a_memory_error_before_its_solve(tmp_path):
    # The paper's task at h = 2 ms (N = 4000, about 110 MiB by the planner's
    # estimate) in a child allowed 64 MiB more address space than it uses,
    # as `ulimit -v` would: refused before the solve.
    script = (
        "import resource, wip\n"
        "spec = wip.Spec(%r)\n"
        "used = int(open('/proc/self/statm').read().split()[0]) * resource.getpagesize()\n"
        "resource.setrlimit(resource.RLIMIT_AS, (used + (64 << 20), resource.RLIM_INFINITY))\n"
        "try:\n"
        "    wip.plan(spec)\n"
        "except wip.PlanMemoryError as e:\n"
        "    print(isinstance(e, MemoryError), 'MiB' in str(e))\n"
    ) % {**paper_dict(), "h": 0.002}
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    assert done.stdout.split() == ["True", "True"], done.stdout + done.stderr


def test_a_controller_that_cannot_be_designed_is_a_track_error(paper_file):
    # Zero state weights: the rest gain's closed loop keeps an eigenvalue at 1.
    zero_weights = {"controller": "lqr-rest", "weights": {"q": [0] * 9}}
    with pytest.raises(wip.TrackError):
        wip.track(paper_file, zero_weights)
    # A robot without a pendulum: the tilt is not controllable.
    with pytest.raises(wip.TrackError):
        wip.lqr_paper({"b": 1e-9})


def test_a_step_without_a_real_solution_is_a_step_error():
    with pytest.raises(wip.StepError):
        wip.Model().step([0, 0, 0, 1.5, 0, 0, 0, 0, 0], [0, 0], 0.5)


def test_a_run_on_another_plan_is_a_report_error(paper_plan):
    other = wip.plan(EXAMPLES / "straight-run.json")
    run = wip.track(other, PUSH)
    with pytest.raises(wip.ReportError):
        wip.report(paper_plan, [run])


def test_an_output_that_cannot_be_written_is_an_output_error(paper_plan, tmp_path):
    with pytest.raises(wip.OutputError):
        paper_plan.save(tmp_path)
    assert isinstance(wip.OutputError("x"), OSError)


def test_a_bad_manifest_line_is_a_batch_error_at_its_line_and_field(cli, tmp_path):
    manifest = tmp_path / "bad.jsonl"
    good = {"kind": "plan", "output": "paper", "spec": str(PAPER)}
    manifest.write_text(json.dumps(good) + "\n" + json.dumps({**good, "output": "b", "kind": "plot"}) + "\n")
    with pytest.raises(wip.BatchError) as raised:
        wip.batch(manifest, out_dir=tmp_path / "out")
    e = raised.value
    assert (e.file, e.line, e.path) == (str(manifest), 2, "kind")
    assert str(e) == cli_message(cli, "batch", manifest, "--out-dir", tmp_path / "cli")


def test_bad_choices_are_value_errors_naming_the_argument(paper_plan):
    for call, name in (
        (lambda: wip.plan(PAPER, model="semi"), "model"),
        (lambda: wip.plan(PAPER, linear_solver="ma27"), "linear_solver"),
        (lambda: wip.track(paper_plan, PUSH, controller="pid"), "controller"),
        (lambda: wip.track(paper_plan, PUSH, seeds=0), "seeds"),
        (lambda: wip.plan(PAPER, time_limit=-1), "time_limit"),
        (lambda: wip.plan(PAPER, starts=0), "starts"),
        (lambda: wip.plan(PAPER, starts=17), "starts"),
        (lambda: wip.replay(paper_plan, threshold=float("nan")), "threshold"),
    ):
        with pytest.raises(ValueError) as raised:
            call()
        assert not isinstance(raised.value, wip.WipError)
        assert str(raised.value).startswith(name)
    with pytest.raises(TypeError):
        wip.plan(3)


def test_every_error_is_a_wip_error_and_a_builtin_category():
    assert issubclass(wip.SpecError, ValueError) and issubclass(wip.SpecError, wip.WipError)
    assert issubclass(wip.SolverError, RuntimeError)
    assert issubclass(wip.StepError, ArithmeticError)
    names = [n for n in wip.__all__ if n.endswith("Error") and n != "WipError"]
    assert all(issubclass(getattr(wip, n), wip.WipError) for n in names)
