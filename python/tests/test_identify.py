"""Identification through the Python API, on data made here: a trajectory of the reference
paper's PSM model, its torques from the model itself. The fit must find torques that explain
the data, and the report must be the one `poekin identify --json` prints for the same files."""

import json
import shutil
import subprocess

import numpy as np
import pytest

import poekin
from conftest import ROOT, cli_binary


@pytest.fixture(scope="module")
def wang():
    return poekin.Robot.from_spec(ROOT / "psm-spec" / "psm-dynamics.toml")


def trajectory(robot, seconds, rate, seed):
    """A sum of sines within the limits; q, qd analytic, tau from the model."""
    rng = np.random.default_rng(seed)
    t = np.arange(int(seconds * rate)) / rate
    lo, hi = robot.lower, robot.upper
    mid, amp = (lo + hi) / 2, 0.3 * (hi - lo) / 2
    q, qd, qdd = (np.zeros((len(t), robot.dof)) for _ in range(3))
    for k in range(1, 4):
        w = 2 * np.pi * 0.1 * k
        a = amp / 3 * rng.uniform(0.5, 1.0, robot.dof)
        ph = rng.uniform(0, 2 * np.pi, robot.dof)
        q += a * np.sin(w * t[:, None] + ph)
        qd += a * w * np.cos(w * t[:, None] + ph)
        qdd -= a * w * w * np.sin(w * t[:, None] + ph)
    q += mid
    tau = robot.inverse_dynamics(q, qd, qdd)
    return np.hstack([q, qd, tau])


def write(path, rows):
    np.savetxt(path, rows, delimiter=",", fmt="%.17g")
    return path


def test_identify_explains_the_data_and_equals_the_cli(wang, tmp_path):
    train = write(tmp_path / "train.csv", trajectory(wang, 30, 200, 1))
    valid = write(tmp_path / "valid.csv", trajectory(wang, 15, 200, 2))
    report = poekin.identify(wang, train, valid, method="all", cutoff=0.0, torque_filter="off", trim=10)
    assert report["robot"] == wang.name and report["joints"] == wang.joint_names
    methods = {m["method"]: m for m in report["methods"]}
    assert set(methods) == {"ols", "wls", "consistent"}
    for name in ("ols", "wls"):
        m = methods[name]
        # qdd comes from differentiating qd numerically: the only error in the data.
        assert max(m["train_rms"]) < 1e-2, m["train_rms"]
        assert max(m["validation_rms"]) < 1e-2, m["validation_rms"]
    cli = cli_binary()
    out = subprocess.run(
        [str(cli), "identify", str(ROOT / "psm-spec" / "psm-dynamics.toml"), str(train),
         "--validate", str(valid), "--json", "--cutoff", "0", "--torque-filter", "off", "--trim", "10"],
        capture_output=True, text=True,
    )
    assert out.returncode in (0, 1), out.stderr  # 1: a consistent fit that is infeasible
    assert json.loads(out.stdout) == report


def test_bad_identify_arguments(wang, tmp_path):
    data = write(tmp_path / "d.csv", trajectory(wang, 5, 200, 3))
    with pytest.raises(ValueError, match='method: expected "ols"'):
        poekin.identify(wang, data, method="magic")
    with pytest.raises(ValueError, match="bounds: no parameter named"):
        poekin.identify(wang, data, bounds={"nope.m": (0.0, 1.0)})
    with pytest.raises(ValueError, match="lower above upper"):
        poekin.identify(wang, data, bounds={wang.dynamics_parameter_names[0]: (2.0, 1.0)})
    bad = tmp_path / "bad.csv"
    bad.write_text("1,2,3\n")
    with pytest.raises(ValueError, match="bad.csv"):
        poekin.identify(wang, bad)
    with pytest.raises(ValueError, match=r"has no \[dynamics\]"):
        poekin.identify(poekin.Robot.shipped("psm_classic"), data)


def test_validate_window_is_the_clis(wang, tmp_path):
    train = write(tmp_path / "train.csv", trajectory(wang, 12, 200, 1))
    valid = write(tmp_path / "valid.csv", trajectory(wang, 12, 200, 2))
    kw = dict(method="ols", cutoff=0.0, torque_filter="off", trim=10)
    report = poekin.identify(wang, train, valid, validate_window=(100, 1100), **kw)
    assert report["validation"]["window"] == [100, 1100]
    whole = poekin.identify(wang, train, valid, **kw)
    assert "window" not in whole["validation"]
    assert report["methods"][0]["validation_rms"] != whole["methods"][0]["validation_rms"]
    out = subprocess.run(
        [str(cli_binary()), "identify", str(ROOT / "psm-spec" / "psm-dynamics.toml"), str(train),
         "--validate", str(valid), "--json", "--method", "ols", "--cutoff", "0", "--torque-filter", "off",
         "--trim", "10", "--validate-window", "100:1100"],
        capture_output=True, text=True,
    )
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout) == report
    with pytest.raises(ValueError, match="reaches beyond rows 10:2390"):
        poekin.identify(wang, train, valid, validate_window=(0, 100), **kw)
    with pytest.raises(ValueError, match="needs validation data"):
        poekin.identify(wang, train, validate_window=(100, 200), **kw)
