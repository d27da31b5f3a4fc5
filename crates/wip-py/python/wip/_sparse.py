"""Sparse matrices in coordinate form."""

from __future__ import annotations

from typing import Any, NamedTuple, Tuple

import numpy as np


class Coo(NamedTuple):
    """A sparse matrix in coordinate form: entry ``k`` is ``values[k]`` at
    ``(rows[k], cols[k])`` (no index repeats)."""

    rows: np.ndarray
    cols: np.ndarray
    values: np.ndarray
    shape: Tuple[int, int]

    def to_scipy(self) -> Any:
        """The matrix as ``scipy.sparse.coo_array`` (SciPy must be installed)."""
        try:
            from scipy import sparse
        except ImportError as e:  # pragma: no cover - depends on the environment
            raise ImportError(
                "SciPy is not installed: pip install scipy, or use format='coo'"
            ) from e
        return sparse.coo_array((self.values, (self.rows, self.cols)), shape=self.shape)

    def to_dense(self) -> np.ndarray:
        """The matrix as a dense array."""
        out = np.zeros(self.shape)
        out[self.rows, self.cols] = self.values
        return out
