"""IK through the Python API: round trips on held-out targets, batches equal to per-call."""

import numpy as np
import pytest

import poekin
from conftest import ROOT, within_limits


@pytest.mark.parametrize("method", ["auto", "closed_form", "dls"])
def test_round_trips_on_held_out_targets(classic, method):
    qs = within_limits(classic, 200, 11)
    targets = classic.fk(qs)
    r = classic.ik(targets, method=method)
    assert r.q.shape == (200, 6) and r.converged.dtype == bool
    assert r.converged.mean() >= 0.99, r.message
    ok = r.converged
    assert np.all(r.position_error[ok] < 1e-9) and np.all(r.orientation_error[ok] < 1e-9)
    # The answers reach the targets (checked by FK, not by the solver's own report), within the
    # limits.
    reached = classic.fk(r.q[ok])
    np.testing.assert_allclose(reached, targets[ok], atol=1e-8)
    assert np.all(r.q >= classic.lower) and np.all(r.q <= classic.upper)


def test_batches_equal_per_call(classic, classic_runtime):
    for robot in (classic, classic_runtime):
        qs = within_limits(robot, 20, 12)
        targets = robot.fk(qs)
        seeds = within_limits(robot, 20, 13)
        for method in ("closed_form", "dls"):
            batch = robot.ik(targets, q0=seeds, method=method)
            for k in (0, 7, 19):
                one = robot.ik(targets[k], q0=seeds[k], method=method)
                assert np.array_equal(one.q, batch.q[k])
                assert one.converged == batch.converged[k]
                assert one.iterations == batch.iterations[k]
                assert one.message == batch.message[k]
        two = robot.ik(targets, q0=seeds, method="dls", threads=2)
        assert np.array_equal(two.q, robot.ik(targets, q0=seeds, method="dls", threads=1).q)


def test_closed_form_picks_the_solution_nearest_the_seed(classic):
    q = np.array([0.3, -0.2, 0.12, 0.7, 0.4, 0.5])
    r = classic.ik(classic.fk(q), q0=q, method="closed_form")
    assert r.converged and r.iterations == 0 and r.message == "converged"
    np.testing.assert_allclose(r.q, q, atol=1e-9)


def test_unreachable_targets_fail_with_a_reason(classic):
    t = np.eye(4)
    t[:3, 3] = [2.0, 0.0, 0.0]  # 2 m from an arm of 0.4 m
    r = classic.ik(t, method="dls")
    assert not r.converged and r.message == "unreachable"


def test_gradient_descent_and_other_robots():
    ur5 = poekin.Robot.from_spec(ROOT / "robots" / "ur5" / "ur5.toml")
    qs = within_limits(ur5, 20, 14)
    r = ur5.ik(ur5.fk(qs), method="auto")  # no closed form: DLS
    assert r.converged.mean() >= 0.9
    classic = poekin.Robot.shipped("psm_classic")
    q = np.array([0.1, 0.1, 0.1, 0.1, 0.1, 0.1])
    r = classic.ik(classic.fk(q), method="gd")
    assert r.position_error < 1e-3
