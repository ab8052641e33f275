"""URDF and dVRK imports through the Python API, and the adapters."""

import numpy as np
import pytest

import poekin
from poekin import dvrk_sim, kdl
from conftest import ROOT, within_limits

DVRK = ROOT / "tests" / "fixtures" / "dvrk"


def test_dvrk_import_equals_the_shipped_arm():
    imported = poekin.Robot.from_dvrk(DVRK / "PSM_Si.json", DVRK / "LARGE_NEEDLE_DRIVER_420006.json")
    shipped = poekin.Robot.shipped("psm_si")
    assert imported.joint_names == shipped.joint_names
    qs = within_limits(shipped, 50, 31)
    np.testing.assert_allclose(
        imported.fk(qs, "tool_tip"), shipped.fk(qs, "tool_tip"), rtol=0, atol=1e-12
    )


def test_urdf_import():
    ur5 = poekin.Robot.from_urdf(ROOT / "tests" / "fixtures" / "urdf" / "ur5.urdf")
    spec = poekin.Robot.from_spec(ROOT / "robots" / "ur5" / "ur5.toml")
    assert ur5.dof == 6
    qs = within_limits(spec, 20, 32)
    frame = spec.default_frame
    if frame in ur5.frames:
        np.testing.assert_allclose(ur5.fk(qs, frame), spec.fk(qs, frame), atol=1e-12)


def test_simulator_adapter_round_trip(classic):
    adapter = dvrk_sim.KinematicsAdapter(classic)
    q = np.array([0.2, 0.1, 0.1, -0.3, 0.2, 0.1])
    pose = adapter.forward(q)
    assert pose.position.shape == (3,) and pose.orientation.shape == (3, 3)
    sol = adapter.solve_ik(pose, seed=q)
    assert sol.success and sol.message == "converged" and sol.iterations == 0
    np.testing.assert_allclose(sol.position, q, atol=1e-9)
    sol = adapter.solve_ik(pose.matrix())
    assert sol.success and sol.position_error < 1e-9


def test_kdl_conversions_round_trip(classic):
    pytest.importorskip("PyKDL")
    t = classic.fk(np.array([0.2, 0.1, 0.1, -0.3, 0.2, 0.1]))
    np.testing.assert_allclose(kdl.from_frame(kdl.to_frame(t)), t, atol=1e-15)
