"""Shared fixtures of the Python package's tests (run by ``make test``).

The command ``wip`` (target/release/wip, or ``$WIP``) writes the reference
documents; ``make test`` builds it before running these tests.
"""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path
from typing import Any, Dict, List

import pytest

import wip

ROOT = Path(__file__).resolve().parents[3]
EXAMPLES = ROOT / "examples"
PAPER = EXAMPLES / "paper-4-waypoints.json"
PUSH = EXAMPLES / "scenarios" / "push.json"
#: The paper's task on a fine grid with a quasi-Newton Hessian and a tight
#: tolerance: hundreds of iterations, seconds of solving, to be interrupted.
SLOW = {
    **json.loads(PAPER.read_text()),
    "h": 0.01,
    "hessian": "lbfgs",
    "solver": {"tol": 1e-14, "max_iter": 3000},
}
#: Fields of a plan document that depend on the machine (wall-clock times).
#: Wall-clock fields, at any depth (a multi-start records one per start and its own).
TIMING_FIELDS = ("solve_seconds", "function_seconds", "wall_seconds")


def wip_binary() -> Path:
    path = Path(os.environ.get("WIP", ROOT / "target" / "release" / "wip"))
    if not path.is_file():
        pytest.fail(f"{path} is missing: build it with `cargo build --release --bin wip`")
    return path


class Cli:
    """The ``wip`` command, run in a scratch folder."""

    def __init__(self, binary: Path, folder: Path) -> None:
        self.binary = binary
        self.folder = folder

    def run(self, *args: Any, check: bool = True, stdin: str = "") -> subprocess.CompletedProcess:
        done = subprocess.run(
            [str(self.binary), *map(str, args)],
            cwd=self.folder,
            capture_output=True,
            text=True,
            input=stdin,
            timeout=300,
        )
        if check and done.returncode != 0:
            raise AssertionError(f"wip {' '.join(map(str, args))}: exit {done.returncode}\n{done.stderr}")
        return done

    def plan(self, spec: Path, name: str, *options: str) -> Path:
        """``wip plan spec -o name.json``: the document's path."""
        out = self.folder / f"{name}.json"
        self.run("plan", spec, "-q", "-o", out, *options)
        return out

    def track(self, plan: Path, scenario: Path, name: str, *options: str) -> Path:
        out = self.folder / f"{name}.track.json"
        self.run("track", plan, "--scenario", scenario, "-q", "-o", out, *options)
        return out


@pytest.fixture(scope="session")
def cli(tmp_path_factory: pytest.TempPathFactory) -> Cli:
    return Cli(wip_binary(), tmp_path_factory.mktemp("cli"))


@pytest.fixture(scope="session")
def paper_plan() -> wip.Plan:
    """The paper's task, planned from Python (not to be changed by tests)."""
    return wip.plan(PAPER)


@pytest.fixture(scope="session")
def paper_file(cli: Cli) -> Path:
    """The paper's task as ``wip plan`` writes it."""
    return cli.plan(PAPER, "paper")


def load_json(path: Path) -> Dict[str, Any]:
    with open(path, encoding="utf-8") as f:
        return json.load(f)


def without_timing(doc: Any) -> Any:
    if isinstance(doc, dict):
        return {k: without_timing(v) for k, v in doc.items() if k not in TIMING_FIELDS}
    if isinstance(doc, list):
        return [without_timing(v) for v in doc]
    return doc


def bits(values: Any) -> List[int]:
    """The bit patterns of numbers (nested lists or arrays), to compare bit for bit."""
    import numpy as np

    return np.ascontiguousarray(np.asarray(values, dtype=np.float64)).view(np.uint64).ravel().tolist()
