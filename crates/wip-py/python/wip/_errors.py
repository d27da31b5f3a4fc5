"""The exceptions of the package.

Every error of the libraries maps to one of these (crates/wip-py/src/errors.rs),
with the message the ``wip`` command prints (without its ``error: ``) and,
where the error has them, the place: ``path`` (the field path, such as
``waypoints[1].t`` or ``params.mb``), ``line`` and ``column`` (1-based, in
the file or JSON text that was read) and ``file``. Files that cannot be read
raise the built-in ``OSError`` (``FileNotFoundError``, ...); Ctrl-C raises
``KeyboardInterrupt``.
"""

from __future__ import annotations

from typing import Optional


class WipError(Exception):
    """Base class of the package's errors, with where the error is."""

    message: str
    path: Optional[str]
    line: Optional[int]
    column: Optional[int]
    file: Optional[str]

    def __init__(
        self,
        message: str,
        *,
        path: Optional[str] = None,
        line: Optional[int] = None,
        column: Optional[int] = None,
        file: Optional[str] = None,
    ) -> None:
        super().__init__(message)
        self.message = message
        self.path = path
        self.line = line
        self.column = column
        self.file = file


class SpecError(WipError, ValueError):
    """A spec that cannot be planned: malformed JSON, an unknown field, a
    value out of range, an unreachable waypoint (``path`` is the field)."""


class DocumentError(WipError, ValueError):
    """A plan (``wip-plan/1``) or track (``wip-track/1``) document that does
    not read (``path`` is the field, ``file`` the file)."""


class ScenarioError(WipError, ValueError):
    """A tracking scenario that cannot be used, or that does not fit its plan."""


class ParamsError(WipError, ValueError):
    """Robot parameters that no robot has (``path`` is the parameter's name)."""


class WarmStartError(WipError, ValueError):
    """A warm-start plan that does not fit the spec (its steps, its timing)."""


class BatchError(WipError, ValueError):
    """A manifest or sweep that cannot run (``file``, ``line``, ``column``
    and the job's field ``path``)."""


class ReportError(WipError, ValueError):
    """A report that cannot be made (a run tracked on another plan)."""


class SolverError(WipError, RuntimeError):
    """IPOPT refused the problem or stopped before a first iterate (an
    option it could not use, a non-finite initial guess, a time limit
    reached during the set-up)."""


class PlanMemoryError(WipError, MemoryError):
    """A plan needs more memory than the process may use (checked before the
    solve), or an allocation during the solve failed; nothing was planned."""


class TrackError(WipError, RuntimeError):
    """A controller that cannot be designed, or a run that cannot be simulated."""


class StepError(WipError, ArithmeticError):
    """A model step without a real solution, or a state that is no longer finite."""


class OutputError(WipError, OSError):
    """An output that cannot be written (a folder that refuses files, ...)."""
