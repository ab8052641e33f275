"""Dynamics through the Python API against Pinocchio's (tests/reference/dynamics), and the
identities that tie inverse dynamics, the regressor, the mass matrix and gravity together."""

import numpy as np
import pytest

import poekin
from conftest import ROOT, reference, within_limits


def rel(a, b):
    return np.abs(np.asarray(a) - np.asarray(b)).max() / max(1.0, np.abs(b).max())


def test_rigid_body_dynamics_match_pinocchio():
    robot = poekin.Robot.from_spec(ROOT / "tests" / "fixtures" / "psm_classic_dynamics.toml")
    ref = reference("dynamics/pinocchio_psm_classic.json")
    assert robot.joint_names == ref["joints"]
    for s in ref["states"]:
        q, qd, qdd = (np.array(s[k]) for k in ("q", "qd", "qdd"))
        assert rel(robot.inverse_dynamics(q, qd, qdd), s["tau"]) < 1e-10
        assert rel(robot.mass_matrix(q), s["mass_matrix"]) < 1e-10
        assert rel(robot.gravity(q), s["gravity"]) < 1e-10


@pytest.fixture(scope="module")
def wang():
    return poekin.Robot.from_spec(ROOT / "psm-spec" / "psm-dynamics.toml")


def test_identities(wang):
    n = wang.dof
    rng = np.random.default_rng(21)
    q = within_limits(wang, 30, 22)
    qd = rng.normal(size=(30, n))
    qdd = rng.normal(size=(30, n))
    tau = wang.inverse_dynamics(q, qd, qdd)
    y = wang.regressor(q, qd, qdd)
    pi = wang.dynamics_parameters
    assert y.shape == (30, n, len(pi)) and len(wang.dynamics_parameter_names) == len(pi)
    np.testing.assert_allclose(y @ pi, tau, atol=1e-9 * max(1.0, np.abs(tau).max()))
    m = wang.mass_matrix(q)
    assert np.allclose(m, np.swapaxes(m, 1, 2), atol=1e-12)
    assert np.all(np.linalg.eigvalsh(m) > 0)
    h = wang.inverse_dynamics(q, qd, np.zeros_like(qdd))
    np.testing.assert_allclose(np.einsum("kij,kj->ki", m, qdd) + h, tau, atol=1e-9)


def test_gravity_is_the_torque_at_rest():
    """On an arm without friction, armature or springs (whose offset and spring terms act at
    rest too), gravity is the torque holding it still."""
    robot = poekin.Robot.from_spec(ROOT / "tests" / "fixtures" / "psm_classic_dynamics.toml")
    q = within_limits(robot, 10, 24)
    zero = np.zeros_like(q)
    np.testing.assert_allclose(robot.gravity(q), robot.inverse_dynamics(q, zero, zero), atol=1e-12)


def test_batches_equal_per_call(wang):
    q = within_limits(wang, 5, 23)
    qd = np.ones_like(q) * 0.1
    qdd = np.ones_like(q) * -0.2
    tau = wang.inverse_dynamics(q, qd, qdd)
    for k in range(5):
        assert np.array_equal(tau[k], wang.inverse_dynamics(q[k], qd[k], qdd[k]))
    with pytest.raises(ValueError, match="qd: shape differs from q's"):
        wang.inverse_dynamics(q, qd[0], qdd)
