"""Every bad argument is a Python exception naming it, never a crash."""

import numpy as np
import pytest

import poekin
from conftest import ROOT


def test_bad_specs_raise_spec_error_with_location(tmp_path):
    with pytest.raises(poekin.SpecError) as e:
        poekin.Robot.from_toml('format_version = 1\nrobot = 3\n')
    assert isinstance(e.value, ValueError)
    assert e.value.path is None and e.value.line == 2 and e.value.column == 9
    assert e.value.field == "robot" and "<string>:2:9" in str(e.value)
    bad = tmp_path / "bad.toml"
    bad.write_text((ROOT / "psm-spec" / "psm-classic.toml").read_text().replace("lower = -1.588", "lower = 9.0", 1))
    with pytest.raises(poekin.SpecError) as e:
        poekin.Robot.from_spec(bad)
    assert e.value.path == str(bad) and e.value.line is not None
    with pytest.raises(poekin.SpecError, match="cannot read|No such file"):
        poekin.Robot.from_spec(tmp_path / "missing.toml")
    with pytest.raises(poekin.SpecError):
        poekin.Robot.from_spec(tmp_path)  # a directory


def test_bad_robot_files_raise_robot_file_error():
    with pytest.raises(poekin.RobotFileError) as e:
        poekin.Robot.from_urdf(ROOT / "tests" / "fixtures" / "urdf" / "bad" / "floating.urdf")
    assert isinstance(e.value, ValueError) and e.value.path.endswith("floating.urdf")
    assert "floating" in e.value.message
    with pytest.raises(poekin.RobotFileError):
        poekin.Robot.from_dvrk(ROOT / "psm-spec" / "psm.toml")  # not JSON


@pytest.mark.parametrize(
    "q, error, message",
    [
        ([0.0] * 5, ValueError, r"q: expected shape \(6,\) or \(N, 6\).*got \(5,\)"),
        (np.float64(1.0), ValueError, r"got a 0-d array"),
        (np.zeros((2, 3, 6)), ValueError, r"got \(2, 3, 6\)"),
        (np.zeros((4, 7)), ValueError, r"got \(4, 7\)"),
        ("abcdef", TypeError, r"q: expected real numbers"),
        ([1, "a", 3, 4, 5, 6], TypeError, r"q: expected real numbers"),
        (object(), TypeError, r"q: expected"),
        (None, TypeError, r"q: expected"),
        (np.zeros(6, dtype=complex), TypeError, r"dtype complex128"),
        (np.array([0, 0, np.nan, 0, 0, 0]), ValueError, r"q\[2\] is not finite: NaN"),
        (np.array([[0.0] * 6, [0, 0, 0, np.inf, 0, 0]]), ValueError, r"q\[1, 3\] is not finite"),
    ],
)
def test_bad_joint_vectors(classic, q, error, message):
    for call in (classic.fk, classic.jacobian, classic.fk_jacobian):
        with pytest.raises(error, match=message):
            call(q)


def test_bad_frames_kinds_and_options(classic):
    q = np.zeros(6)
    with pytest.raises(ValueError, match='unknown frame "nope"'):
        classic.fk(q, "nope")
    with pytest.raises(IndexError, match="frame: index 7 out of range"):
        classic.fk(q, 7)
    with pytest.raises(IndexError):
        classic.fk(q, -1)
    with pytest.raises(TypeError, match="frame: expected a frame name"):
        classic.fk(q, 1.5)
    with pytest.raises(ValueError, match='kind: expected "space", "body" or "analytic"'):
        classic.jacobian(q, kind="hybrid")
    with pytest.raises(ValueError, match='order: expected "omega_v" or "v_omega"'):
        classic.jacobian(q, order="linear_first")
    with pytest.raises(ValueError, match="threads: must be at least 1"):
        classic.fk(np.zeros((3, 6)), threads=0)
    assert classic.fk(q, 3).shape == (4, 4)  # an index is a frame too
    # A large q is evaluated (FK of any finite q is defined), a huge wrong N is refused
    # before any work.
    assert np.all(np.isfinite(classic.fk(np.full(6, 1e6))))
    with pytest.raises(ValueError, match=r"got \(1000000, 5\)"):
        classic.fk(np.zeros((1_000_000, 5)))


def test_bad_ik_arguments(classic):
    t = classic.fk(np.array([0.3, -0.2, 0.12, 0.7, 0.4, 0.5]))
    with pytest.raises(ValueError, match=r"target: expected shape \(4, 4\) or \(N, 4, 4\)"):
        classic.ik(t[:3])
    bad = t.copy()
    bad[0, 0] = 2.0
    with pytest.raises(ValueError, match="target: target is not a rigid transform"):
        classic.ik(bad)
    bad = t.copy()
    bad[1, 3] = np.nan
    with pytest.raises(ValueError, match="target"):
        classic.ik(bad)
    with pytest.raises(ValueError, match=r"target\[1\]: target is not a rigid transform"):
        classic.ik(np.stack([t, 2 * t]))
    with pytest.raises(ValueError, match=r"q0\[2\] \(insertion\) = 0.5 is outside the joint limits"):
        classic.ik(t, q0=[0, 0, 0.5, 0, 0, 0])
    with pytest.raises(ValueError, match="q0: 3 seeds for 2 targets"):
        classic.ik(np.stack([t, t]), q0=np.zeros((3, 6)))
    with pytest.raises(ValueError, match='method: expected "auto"'):
        classic.ik(t, method="newton")
    with pytest.raises(ValueError, match="options of the numeric methods"):
        classic.ik(t, method="closed_form", max_iterations=3)
    ur5 = poekin.Robot.from_spec(ROOT / "robots" / "ur5" / "ur5.toml")
    with pytest.raises(ValueError, match="closed_form.*unavailable"):
        ur5.ik(ur5.fk(np.zeros(6)), method="closed_form")


def test_dynamics_of_a_spec_without_dynamics(classic):
    with pytest.raises(ValueError, match=r"has no \[dynamics\] section"):
        classic.gravity(np.zeros(6))
