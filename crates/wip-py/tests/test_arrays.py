"""Arrays have the documented shapes and dtypes, are read-only, and hold the
results' own buffers (not copies)."""

from __future__ import annotations

import numpy as np
import pytest

import wip
from conftest import PUSH


def address(a: np.ndarray) -> int:
    return a.__array_interface__["data"][0]


def assert_moved_read_only(a: np.ndarray, shape) -> None:
    assert a.shape == shape
    assert a.dtype == np.float64
    assert a.flags.c_contiguous
    assert not a.flags.writeable
    # The buffer is Rust's, handed over: NumPy does not own a copy of it.
    assert not a.flags.owndata and a.base is not None
    assert type(a.base).__name__ == "PySliceContainer"


def test_plan_arrays_have_the_documented_shapes_and_are_the_solves_buffers(paper_plan):
    n = paper_plan.n_steps
    assert_moved_read_only(paper_plan.states, (n + 1, 9))
    assert_moved_read_only(paper_plan.controls, (n, 2))
    assert_moved_read_only(paper_plan.t, (n + 1,))
    m = paper_plan.multipliers
    assert_moved_read_only(m.dynamics, (9 * n,))
    nvars = 11 * n + 9
    assert_moved_read_only(m.bound_lower, (nvars,))
    assert_moved_read_only(m.bound_upper, (nvars,))


def test_each_access_returns_the_same_array(paper_plan):
    assert paper_plan.states is paper_plan.states
    assert address(paper_plan.controls) == address(paper_plan.controls)


def test_plan_arrays_cannot_be_changed_behind_save(paper_plan):
    with pytest.raises(ValueError):
        paper_plan.states[0, 0] = 1.0
    with pytest.raises(ValueError):
        paper_plan.states.setflags(write=True)


def test_a_loaded_plans_arrays_are_moved_too(paper_file):
    plan = wip.load_plan(paper_file)
    assert_moved_read_only(plan.states, (plan.n_steps + 1, 9))


def test_track_arrays_have_the_documented_shapes(paper_plan):
    run = wip.track(paper_plan, PUSH)
    m = len(run.t) - 1
    assert m == paper_plan.n_steps * run.plant_substeps
    assert_moved_read_only(run.states, (m + 1, 9))
    assert_moved_read_only(run.reference, (m + 1, 9))
    assert_moved_read_only(run.controls, (m, 2))
    assert_moved_read_only(run.position_error, (m + 1,))
    assert_moved_read_only(run.heading_error, (m + 1,))
    assert run.states is run.states


def test_replay_arrays_have_the_documented_shapes(paper_plan):
    r = wip.replay(paper_plan)
    rows = len(r.t)
    assert_moved_read_only(r.states, (rows, 9))
    assert_moved_read_only(r.position_deviation, (rows,))


def test_arguments_take_any_array_like():
    model = wip.Model()
    x = np.zeros(9)
    as_list = model.step([0.0] * 9, [0.01, 0.01], 0.05)
    as_ints = model.step(np.zeros(9, dtype=np.int32), np.array([0.01, 0.01]), 0.05)
    strided = np.zeros((9, 2))[:, 0]  # not contiguous
    assert not strided.flags.c_contiguous
    as_view = model.step(strided, (0.01, 0.01), 0.05)
    assert np.array_equal(as_list, model.step(x, [0.01, 0.01], 0.05))
    assert np.array_equal(as_ints, as_list) and np.array_equal(as_view, as_list)
    assert as_list.shape == (9,) and as_list.dtype == np.float64


def test_arrays_of_the_wrong_shape_are_value_errors_naming_the_argument():
    model = wip.Model()
    with pytest.raises(ValueError, match="^state: expected 9 numbers"):
        model.step(np.zeros(8), [0, 0], 0.05)
    with pytest.raises(ValueError, match=r"^states: expected an array of shape \(3, 9\)"):
        model.residuals(np.zeros((2, 9)), np.zeros((2, 2)), 0.05)
