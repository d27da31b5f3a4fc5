"""Python values as the JSON the libraries read."""

from __future__ import annotations

import json
import math
import numbers
from typing import Any, Type

from . import _errors
from ._errors import SpecError, WipError


def _plain(value: Any, path: str, error: Type[WipError] = SpecError) -> Any:
    """``value`` with NumPy arrays and scalars made lists and numbers;
    a non-finite number raises ``error`` naming its field."""
    if isinstance(value, dict) or hasattr(value, "keys"):
        out = {}
        for key in value.keys():
            out[str(key)] = _plain(value[key], f"{path}.{key}" if path else str(key), error)
        return out
    if isinstance(value, (str, bool)) or value is None:
        return value
    if hasattr(value, "tolist") and not isinstance(value, numbers.Number):
        return _plain(value.tolist(), path, error)
    if isinstance(value, numbers.Integral):
        return int(value)
    if isinstance(value, numbers.Real):
        number = float(value)
        if not math.isfinite(number):
            raise error(f"field `{path}`: {number} is not a finite number", path=path)
        return number
    if isinstance(value, (list, tuple)):
        return [_plain(v, f"{path}[{i}]", error) for i, v in enumerate(value)]
    if hasattr(value, "item"):
        return _plain(value.item(), path, error)
    raise TypeError(f"{path or 'value'}: {type(value).__name__} is not a JSON value")


def to_json(value: Any, error: str = "SpecError") -> str:
    """A dict (of dicts, lists, numbers, NumPy arrays) as JSON text; a
    non-finite number raises the exception named ``error``."""
    return json.dumps(_plain(value, "", getattr(_errors, error)), indent=1)
