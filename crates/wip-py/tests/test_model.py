"""``wip.Model`` for people who build their own NLPs: steps, residuals and
the sparse Jacobian, checked by independent routes."""

from __future__ import annotations

import numpy as np
import pytest

import wip

H = 0.05


@pytest.fixture(scope="module")
def trajectory():
    """A rollout of the explicit model under varied torques, from a tilted state."""
    model = wip.Model({"mb": 0.3})
    rng = np.random.default_rng(7)
    controls = rng.uniform(-0.01, 0.01, size=(6, 2))
    start = np.array([0.5, -0.2, 0.3, 0.05, 0.0, 0.0, 0.1, 0.5, 0.4])
    return model, model.rollout(start, controls, H), controls


def test_rollout_is_the_steps_one_after_another(trajectory):
    model, states, controls = trajectory
    x = states[0]
    for k, u in enumerate(controls):
        x = model.step(x, u, H)
        assert np.array_equal(x, states[k + 1])


def test_the_explicit_step_solves_the_implicit_equations(trajectory):
    model, states, controls = trajectory
    for k, u in enumerate(controls):
        r = model.implicit_residual(states[k], u, states[k + 1], H)
        assert r.shape == (9,)
        assert np.max(np.abs(r)) < 1e-12


def test_residuals_vanish_on_a_rollout_with_either_model(trajectory):
    model, states, controls = trajectory
    explicit = model.residuals(states, controls, H)
    implicit = model.residuals(states, controls, H, model="implicit")
    assert explicit.shape == implicit.shape == (9 * len(controls),)
    assert np.max(np.abs(explicit)) < 1e-12
    assert np.max(np.abs(implicit)) < 1e-12
    off = states.copy()
    off[3, 3] += 1e-3
    assert np.max(np.abs(model.residuals(off, controls, H)[18:36])) > 1e-6


@pytest.mark.parametrize("formulation", ["explicit", "implicit"])
def test_the_jacobian_is_the_residuals_finite_differences(trajectory, formulation):
    model, states, controls = trajectory
    rng = np.random.default_rng(1)
    states = states + 1e-3 * rng.standard_normal(states.shape)  # off the manifold
    jac = model.jacobian(states, controls, H, model=formulation)
    n = len(controls)
    assert jac.shape == (9 * n, 11 * n + 9)
    assert jac.rows.dtype == jac.cols.dtype == np.int64 and jac.values.dtype == np.float64
    z = wip.pack(states, controls)

    def residuals(z):
        return model.residuals(*wip.unpack(z), H, model=formulation)

    dense = jac.to_dense()
    eps = 1e-6
    for j in range(len(z)):
        dz = np.zeros_like(z)
        dz[j] = eps
        column = (residuals(z + dz) - residuals(z - dz)) / (2 * eps)
        np.testing.assert_allclose(dense[:, j], column, rtol=1e-6, atol=1e-7, err_msg=f"column {j}")


def test_the_jacobians_pattern_does_not_depend_on_the_point(trajectory):
    model, states, controls = trajectory
    a = model.jacobian(states, controls, H)
    b = model.jacobian(states + 0.01, controls - 0.001, H)
    assert np.array_equal(a.rows, b.rows) and np.array_equal(a.cols, b.cols)
    assert len({(r, c) for r, c in zip(a.rows, a.cols)}) == len(a.rows)


def test_scipy_gets_the_same_matrix(trajectory):
    sparse = pytest.importorskip("scipy.sparse")
    model, states, controls = trajectory
    jac = model.jacobian(states, controls, H, format="scipy")
    assert isinstance(jac, sparse.coo_array)
    assert np.array_equal(jac.toarray(), model.jacobian(states, controls, H).to_dense())


def test_pack_and_unpack_are_the_nlp_layout(trajectory):
    _, states, controls = trajectory
    z = wip.pack(states, controls)
    n = len(controls)
    assert z.shape == (11 * n + 9,)
    assert np.array_equal(z[:9], states[0]) and np.array_equal(z[9:11], controls[0])
    assert np.array_equal(z[-9:], states[-1])
    s, c = wip.unpack(z)
    assert np.array_equal(s, states) and np.array_equal(c, controls)
    with pytest.raises(ValueError):
        wip.unpack(np.zeros(11 * n + 8))


def test_a_plans_residuals_are_its_own(paper_plan):
    model = wip.Model(paper_plan.params)
    r = model.residuals(paper_plan.states, paper_plan.controls, paper_plan.h)
    assert np.max(np.abs(r)) == paper_plan.max_dynamics_residual


def test_parameters_from_a_dict_keep_the_others_of_model_md():
    default = wip.Model().params
    heavy = wip.Model({"mb": 0.3}).params
    assert heavy["mb"] == 0.3
    assert {k: v for k, v in heavy.items() if k != "mb"} == {k: v for k, v in default.items() if k != "mb"}
    assert wip.Model(kinematics="rolling").params["kinematics"] == "rolling"


def test_energy_is_the_potential_at_rest():
    model = wip.Model()
    p = model.params
    upright = model.energy(np.zeros(9))
    assert upright == pytest.approx(p["mb"] * p["b"] * p["g"], rel=1e-15)
