"""Plan and track motions of wheeled inverted pendulums (Segway-like robots)
with structure-preserving (variational) discretisation, from Python.

The package binds the libraries behind the ``wip`` command: the planner
(the optimal control problem (19)-(20), solved by IPOPT), replays,
closed-loop tracking (LQR, TVLQR, NMPC under disturbances), the
variational model itself, reports and batches. Results are NumPy arrays
and equal the command's documents bit for bit.

>>> import wip
>>> plan = wip.plan("examples/paper-4-waypoints.json")
>>> plan.converged, plan.states.shape            # (N+1, 9): x, y, θ, α, φ1, φ2, vα, vφ1, vφ2
(True, (161, 9))
>>> run = wip.track(plan, "examples/scenarios/push.json", controller="tvlqr-dob")
>>> run.metrics["fell"]
False
>>> wip.report(plan, [run], "out/report.html")
'out/report.html'

Errors are ``wip.WipError`` subclasses with the field path, line and
column (``wip.SpecError``, ``wip.DocumentError``, ...). Long calls release
the GIL and answer Ctrl-C; nothing is printed unless ``verbose=True``.
"""

from ._wip import (
    IPOPT_VERSION,
    Model,
    Multipliers,
    Plan,
    Replay,
    Spec,
    Track,
    __version__,
    load_plan,
    load_track,
    lqr_paper,
    pack,
    plan,
    replay,
    report,
    track,
    unpack,
)
from ._batch import BatchResult, batch
from ._errors import (
    BatchError,
    DocumentError,
    OutputError,
    ParamsError,
    ReportError,
    ScenarioError,
    SolverError,
    PlanMemoryError,
    SpecError,
    StepError,
    TrackError,
    WarmStartError,
    WipError,
)
from ._sparse import Coo
from ._status import Status

__all__ = [
    "IPOPT_VERSION",
    "BatchError",
    "BatchResult",
    "Coo",
    "DocumentError",
    "Model",
    "Multipliers",
    "OutputError",
    "ParamsError",
    "Plan",
    "Replay",
    "ReportError",
    "ScenarioError",
    "SolverError",
    "PlanMemoryError",
    "Spec",
    "SpecError",
    "Status",
    "StepError",
    "Track",
    "TrackError",
    "WarmStartError",
    "WipError",
    "__version__",
    "batch",
    "load_plan",
    "load_track",
    "lqr_paper",
    "pack",
    "plan",
    "replay",
    "report",
    "track",
    "unpack",
]
