"""``wip.batch``: the job system of ``wip batch`` from Python."""

from __future__ import annotations

import dataclasses
import json
import os
from typing import Any, Dict, Iterable, List, Mapping, Optional, Union

from . import _wip
from ._convert import _plain
from ._errors import BatchError

#: The fields of a job that name files (resolved against the current folder
#: when jobs are given as dicts).
_FILE_FIELDS = ("spec", "plan", "scenario")


@dataclasses.dataclass(frozen=True)
class BatchResult:
    """How a batch went, and its merged summary.

    ``counts`` holds the jobs by status (``ok``, ``not_converged``,
    ``failed``, ``missing``), ``problems`` the jobs that did not end ok
    (``line``, ``job``, ``status``, ``reason``); ``summary`` is
    ``summary.json`` (``wip-batch-summary/1``) as a dict when merged, and
    ``summary_csv`` / ``report`` the merged files."""

    manifest: str
    out_dir: str
    jobs: int
    counts: Dict[str, int]
    ran: int
    skipped: int
    runs_fell: int
    problems: List[Dict[str, Any]]
    summary: Optional[Dict[str, Any]]
    summary_csv: Optional[str]
    report: Optional[str]

    @property
    def ok(self) -> bool:
        """Whether every job ended ok."""
        return self.counts.get("ok", 0) == self.jobs


def _write_manifest(jobs: Iterable[Mapping[str, Any]], out_dir: str) -> str:
    """Jobs given as dicts, as a manifest in ``out_dir`` (their file fields
    made absolute, so that they name the files the caller meant)."""
    lines = []
    for job in jobs:
        job = _plain(job, "", BatchError)
        for field in _FILE_FIELDS:
            if isinstance(job.get(field), str):
                job[field] = os.path.abspath(job[field])
        lines.append(json.dumps(job, sort_keys=True))
    os.makedirs(out_dir, exist_ok=True)
    path = os.path.join(out_dir, "manifest.jsonl")
    text = "\n".join(lines) + "\n"
    try:
        with open(path, encoding="utf-8") as f:
            if f.read() == text:
                return path
    except FileNotFoundError:
        pass
    tmp = path + ".tmp"
    with open(tmp, "w", encoding="utf-8") as f:
        f.write(text)
    os.replace(tmp, path)
    return path


def batch(
    manifest_or_jobs: Union[str, "os.PathLike[str]", Iterable[Mapping[str, Any]]],
    *,
    jobs: Optional[int] = None,
    out_dir: Optional[Union[str, "os.PathLike[str]"]] = None,
    linear_solver: Optional[str] = None,
    retry_failed: bool = False,
    merge: bool = True,
    verbose: bool = False,
) -> BatchResult:
    """Run many plan and track jobs (``wip batch``), resumably, and merge them.

    ``manifest_or_jobs`` is a manifest file (JSON lines, one job a line:
    docs/CONTRACTS.md) or a list of job dicts (``{"kind": "plan", "output":
    "paper", "spec": "examples/paper-4-waypoints.json", "overrides":
    {"params": {"mb": 0.3}}}``; their paths are taken from the current
    folder, and they are written to ``out_dir/manifest.jsonl``). The jobs
    run on ``jobs`` threads (default: one per core) into ``out_dir``
    (default ``out/<manifest name>``, ``out/batch`` for dicts), each output
    with a record; jobs already done with the same inputs are skipped, so
    an interrupted batch picks up where it stopped. With ``merge`` the
    records are gathered into ``summary.csv``, ``summary.json`` and
    ``report.html``. Results equal ``wip batch``'s bit for bit.

    >>> r = wip.batch([{"kind": "plan", "output": "heavy", "spec": "examples/paper-4-waypoints.json",
    ...                 "overrides": {"params": {"mb": 0.3}}}], out_dir="out/heavy")
    >>> r.ok, r.summary["rows"][0]["status"]
    (True, 'ok')
    """
    if isinstance(manifest_or_jobs, (str, os.PathLike)):
        manifest = os.fspath(manifest_or_jobs)
        stem = os.path.splitext(os.path.basename(manifest))[0] or "batch"
        folder = os.fspath(out_dir) if out_dir is not None else os.path.join("out", stem)
    else:
        folder = os.fspath(out_dir) if out_dir is not None else os.path.join("out", "batch")
        manifest = _write_manifest(manifest_or_jobs, folder)
    threads = jobs if jobs is not None else (os.cpu_count() or 1)
    ran = _wip.run_batch(manifest, folder, threads, linear_solver, retry_failed, verbose)
    summary = summary_csv = report = None
    if merge:
        merged = _wip.merge_batch(manifest, folder)
        with open(merged["json"], encoding="utf-8") as f:
            summary = json.load(f)
        summary_csv, report = merged["csv"], merged["html"]
    return BatchResult(
        manifest=manifest,
        out_dir=folder,
        jobs=ran["jobs"],
        counts=ran["counts"],
        ran=ran["ran"],
        skipped=ran["skipped"],
        runs_fell=ran["runs_fell"],
        problems=ran["problems"],
        summary=summary,
        summary_csv=summary_csv,
        report=report,
    )
