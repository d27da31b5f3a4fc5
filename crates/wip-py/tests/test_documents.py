"""Results from Python equal the ``wip`` command's documents bit for bit."""

from __future__ import annotations

import json

import numpy as np
import pytest

import wip
from conftest import EXAMPLES, PAPER, PUSH, bits, load_json, without_timing


@pytest.mark.parametrize(
    "spec, options, keywords",
    [
        ("paper-4-waypoints", (), {}),
        ("paper-4-waypoints", ("--model", "implicit"), {"model": "implicit"}),
        ("paper-4-waypoints", ("--hessian", "lbfgs"), {"hessian": "lbfgs"}),
        ("paper-4-waypoints", ("--linear-solver", "mumps"), {"linear_solver": "mumps"}),
        ("obstacles-10", (), {}),
        ("min-time", (), {}),
        ("infeasible-tight-torque", (), {}),
    ],
)
def test_plan_is_the_commands_document(cli, spec, options, keywords):
    path = EXAMPLES / f"{spec}.json"
    file = cli.folder / ("-".join([spec, *options]).replace("--", "") + ".json")
    done = cli.run("plan", path, "-q", "-o", file, *options, check=False)
    assert done.returncode == (1 if spec.startswith("infeasible") else 0), done.stderr
    expected = load_json(file)
    plan = wip.plan(path, **keywords)
    assert bits(plan.states) == bits(expected["states"])
    assert bits(plan.controls) == bits(expected["controls"])
    assert bits(plan.t) == bits(expected["t"])
    assert bits([plan.objective]) == bits([expected["objective"]])
    assert plan.iterations == expected["iterations"]
    assert plan.converged == expected["converged"]
    # Every other field too, but the wall-clock times.
    assert without_timing(json.loads(plan.to_json())) == without_timing(expected)


def test_warm_start_from_a_plan_is_the_commands_init_file(cli, paper_file):
    expected = load_json(cli.plan(PAPER, "warm", "--model", "implicit", "--init", paper_file))
    from_object = wip.plan(PAPER, model="implicit", init=wip.load_plan(paper_file))
    from_path = wip.plan(PAPER, model="implicit", init=str(paper_file))
    assert bits(from_object.states) == bits(from_path.states) == bits(expected["states"])
    assert from_object.iterations == from_path.iterations == expected["iterations"]
    assert from_path.init == expected["init"]


def test_warm_start_from_the_solution_converges_at_once(paper_plan):
    cold = wip.plan(PAPER, model="implicit")
    warm = wip.plan(PAPER, model="implicit", init=cold)
    assert warm.converged
    assert warm.iterations < cold.iterations
    np.testing.assert_allclose(warm.states, cold.states, rtol=0, atol=1e-8)


def test_track_is_the_commands_document(cli, paper_file):
    expected = load_json(cli.track(paper_file, PUSH, "push", "--controller", "tvlqr-dob"))
    run = wip.track(wip.load_plan(paper_file), PUSH, controller="tvlqr-dob")
    assert bits(run.states) == bits(expected["states"])
    assert bits(run.controls) == bits(expected["controls"])
    assert bits(run.reference) == bits(expected["reference"])
    assert json.loads(run.to_json()) == expected


def test_several_seeds_are_the_commands_with_every_seeds_metrics(cli, paper_file):
    scenario = EXAMPLES / "scenarios" / "noise.json"
    expected = load_json(cli.track(paper_file, scenario, "noise", "--seeds", "6"))
    run = wip.track(paper_file, scenario, seeds=6, threads=1)
    assert json.loads(run.to_json()) == expected
    assert run.seeds["n"] == 6
    assert len(run.seed_metrics) == 6
    worst = max(m["final_position_error"] for m in run.seed_metrics)
    assert run.final_position_error == worst


def test_nmpc_is_the_commands_with_its_timing_block(cli, paper_file):
    scenario = EXAMPLES / "scenarios" / "nmpc-two-pushes-late.json"
    expected = load_json(cli.track(paper_file, scenario, "nmpc", "--seeds", "1"))
    run = wip.track(paper_file, scenario, seeds=1)
    assert run.controller == "nmpc"
    assert bits(run.states) == bits(expected["states"])
    assert bits(run.controls) == bits(expected["controls"])
    assert run.metrics == expected["metrics"] and run.nmpc == expected["nmpc"]
    # The step solves' times are the machine's; their iterations are not.
    assert run.timing.keys() == expected["timing"].keys()
    assert run.timing["step_iterations"] == expected["timing"]["step_iterations"]
    assert run.timing["steps"] == expected["timing"]["steps"]


def test_track_from_a_dict_is_the_track_from_its_file(paper_file):
    scenario = load_json(PUSH)
    from_dict = wip.track(paper_file, scenario)
    from_file = wip.track(paper_file, PUSH)
    from_text = wip.track(paper_file, json.dumps(scenario))
    assert bits(from_dict.states) == bits(from_file.states) == bits(from_text.states)


def test_replay_is_the_commands(cli, paper_file):
    out = cli.folder / "replay.json"
    cli.run("replay", paper_file, "-o", out)
    expected = load_json(out)
    r = wip.replay(paper_file)
    for field in ("t", "states", "position_deviation", "state_deviation", "heading_deviation"):
        assert bits(getattr(r, field)) == bits(expected[field]), field
    assert r.first_exceeds == expected["first_exceeds"]
    assert r.final_position_deviation == expected["final_position_deviation"]
    assert r.failure == expected["failure"]


def test_lqr_paper_is_the_commands(cli):
    expected = json.loads(cli.run("lqr", "--paper", "--json", "--damping", "0.001", "--h", "0.01").stdout)
    d = wip.lqr_paper(damping=0.001, h=0.01)
    for field in ("A", "B", "K"):
        assert bits(d[field]) == bits(expected[field]), field
    eig = np.array([[z.real, z.imag] for z in d["eigenvalues"]])
    assert bits(eig) == bits(expected["eigenvalues"])
    shared = set(expected) - {"A", "B", "K", "eigenvalues", "linearisation_check"}
    assert {k: d[k] for k in shared} == {k: expected[k] for k in shared}
    assert d["K"].shape == (2, 6) and d["eigenvalues"].dtype == np.complex128


def test_model_step_is_the_commands(cli):
    query = {"h": 0.05, "state": [0, 0, 0.1, 0.05, 0, 0, 0.2, 1, -1], "tau": [0.01, -0.02]}
    params = EXAMPLES / "lab" / "robot.json"
    out = cli.run("step", "--params", params, "--kinematics", "rolling", stdin=json.dumps(query))
    model = wip.Model(params, kinematics="rolling")
    assert bits(model.step(query["state"], query["tau"], query["h"])) == bits(json.loads(out.stdout)["state"])


def test_batch_is_the_commands(cli, tmp_path):
    manifest = EXAMPLES / "batch" / "small.jsonl"
    cli.run("batch", manifest, "--jobs", "2", "--out-dir", cli.folder / "small", "-q")
    result = wip.batch(manifest, jobs=2, out_dir=tmp_path / "small")
    assert result.ok and result.jobs == 5 and result.ran == 5
    for plan in ("paper", "paper-heavy", "slalom-implicit"):
        mine = load_json(tmp_path / "small" / f"{plan}.plan.json")
        theirs = load_json(cli.folder / "small" / f"{plan}.plan.json")
        assert without_timing(mine) == without_timing(theirs), plan
    for track in ("paper-push-dob", "paper-noise"):
        mine = load_json(tmp_path / "small" / f"{track}.track.json")
        theirs = load_json(cli.folder / "small" / f"{track}.track.json")
        assert mine == theirs, track
    assert [j["status"] for j in result.summary["rows"]] == ["ok"] * 5
    again = wip.batch(manifest, jobs=2, out_dir=tmp_path / "small")
    assert again.ran == 0 and again.skipped == 5


def test_batch_of_job_dicts_runs_them(tmp_path):
    jobs = [
        {"kind": "plan", "output": f"mb-{mb}", "spec": str(PAPER), "overrides": {"params": {"mb": mb}}}
        for mb in (0.2, np.float64(0.3))
    ]
    result = wip.batch(jobs, jobs=2, out_dir=tmp_path / "sweep")
    assert result.ok
    heavy = wip.load_plan(tmp_path / "sweep" / "mb-0.3.plan.json")
    direct = wip.plan(wip.Spec(PAPER).with_overrides({"params": {"mb": 0.3}}))
    assert heavy.objective == direct.objective
    assert heavy.params["mb"] == 0.3
