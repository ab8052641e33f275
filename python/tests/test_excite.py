"""Excitation design through the Python API: the report and the samples must be what
`poekin excite --json` and its `--csv` give for the same options, the trajectory must respect
the limits it reports, and the samples must be the Fourier series and its derivatives."""

import csv
import json
import subprocess

import numpy as np
import pytest

import poekin
from conftest import ROOT, cli_binary

SPEC = ROOT / "psm-spec" / "psm-dynamics.toml"
SMALL = dict(harmonics=2, iterations=20, starts=2, seed=7)


@pytest.fixture(scope="module")
def wang():
    return poekin.Robot.from_spec(SPEC)


@pytest.fixture(scope="module")
def report(wang):
    return poekin.excite(wang, **SMALL)


def test_the_report_is_the_clis(report, tmp_path):
    out_csv = tmp_path / "x.csv"
    run = subprocess.run(
        [str(cli_binary()), "excite", str(SPEC), "--harmonics", "2", "--iterations", "20", "--starts", "2",
         "--seed", "7", "--json", "--csv", str(out_csv)],
        capture_output=True, text=True,
    )
    assert run.returncode in (0, 1), run.stderr  # 1: a limit crossed (reported)
    theirs = json.loads(run.stdout)
    ours = dict(report)
    # Wall-clock time is the only field that differs between two runs.
    assert isinstance(ours.pop("seconds"), float) and isinstance(theirs.pop("seconds"), float)
    assert ours == theirs
    # The CSV's values are excitation_samples' (measured space, one period at 200 Hz).
    with open(out_csv, newline="") as f:
        rows = list(csv.reader(f))
    header, data = rows[0], np.array(rows[1:], dtype=float)
    t = data[:, 0]
    q, qd, qdd = poekin.excitation_samples(poekin.Robot.from_spec(SPEC), report["coefficients"], t)
    n = q.shape[1]
    assert header[1].startswith("q.") and len(header) == 1 + 3 * n
    assert np.array_equal(data[:, 1 : 1 + n], q)
    assert np.array_equal(data[:, 1 + n : 1 + 2 * n], qd)
    assert np.array_equal(data[:, 1 + 2 * n :], qdd)


def test_the_trajectory_keeps_the_limits_it_reports(wang, report):
    c = report["coefficients"]
    t = np.linspace(0.0, 1.0 / c["f0"], 2001)
    q, qd, _ = poekin.excitation_samples(wang, c, t, space="model")
    joints = report["joints"]
    assert [j["name"] for j in joints] == wang.joint_names
    for i, j in enumerate(joints):
        assert j["lower"] <= j["min"] <= j["max"] <= j["upper"] or not report["within_limits"]
        # Sampled more densely here than the report: never beyond its extremes by more than
        # the curve moves between two of its instants.
        assert q[:, i].min() >= j["min"] - 1e-3 and q[:, i].max() <= j["max"] + 1e-3
        assert np.abs(qd[:, i]).max() <= j["max_speed"] + 1e-3
    assert report["condition"] <= report["condition_start"]
    assert report["harmonics"] == 2 and report["base_parameters"] > 0


def test_samples_are_the_series_and_its_derivatives(wang, report):
    c = report["coefficients"]
    t = np.linspace(0.0, 3.0, 301)
    q, qd, qdd = poekin.excitation_samples(wang, c, t, space="model")
    f0, q0, a, b = c["f0"], np.array(c["q0"]), np.array(c["a"]), np.array(c["b"])
    w = 2 * np.pi * f0 * np.arange(1, a.shape[1] + 1)
    s, co = np.sin(np.outer(t, w)), np.cos(np.outer(t, w))
    expect_q = q0 + s @ (a / w).T - co @ (b / w).T
    expect_qd = co @ a.T + s @ b.T
    expect_qdd = -s @ (a * w).T + co @ (b * w).T
    np.testing.assert_allclose(q, expect_q, rtol=0, atol=1e-12)
    np.testing.assert_allclose(qd, expect_qd, rtol=0, atol=1e-12)
    np.testing.assert_allclose(qdd, expect_qdd, rtol=0, atol=1e-11)
    # Measured space: the spec's coupling applied to the wrist's model coordinates.
    mq, _, _ = poekin.excitation_samples(wang, c, t)
    assert np.array_equal(mq[:, :4], q[:, :4])
    assert not np.allclose(mq[:, 4:], q[:, 4:])


def test_given_coefficients_are_evaluated(wang, report):
    again = poekin.excite(wang, coefficients=report["coefficients"], samples=report["samples_per_period"])
    assert again["condition"] == pytest.approx(report["condition"], rel=1e-12)
    assert again["evaluations"] == 0 and again["condition_start"] is None
    assert again["coefficients"] == report["coefficients"]


def test_bad_excitation_arguments(wang):
    classic = poekin.Robot.shipped("psm_classic")
    with pytest.raises(ValueError, match=r"has no \[dynamics\]"):
        poekin.excite(classic)
    with pytest.raises(ValueError, match="harmonics"):
        poekin.excite(wang, harmonics=0)
    with pytest.raises(ValueError, match="harmonics: 1000 is outside 1..=100"):
        poekin.excite(wang, harmonics=1000)
    with pytest.raises(ValueError, match="samples: .* is outside"):
        poekin.excite(wang, samples=10**9)
    with pytest.raises(ValueError, match="f0"):
        poekin.excite(wang, f0=float("nan"))
    with pytest.raises(ValueError, match=r"velocity: expected one number or shape \(7,\)"):
        poekin.excite(wang, velocity=[1.0, 2.0])
    with pytest.raises(ValueError, match="velocity limit -1 must be finite and > 0"):
        poekin.excite(wang, velocity=-1.0, **SMALL)
    with pytest.raises(TypeError, match="coefficients: expected a dict"):
        poekin.excite(wang, coefficients={"f0": object()})
    with pytest.raises(ValueError, match="coefficients: "):
        poekin.excite(wang, coefficients={"f0": 0.2})
    with pytest.raises(ValueError, match="coefficients: for 1 joints, psm_dynamics has 7"):
        poekin.excitation_samples(wang, {"f0": 0.2, "q0": [0.0], "a": [[0.0]], "b": [[0.0]]}, [0.0])
    c = {"f0": 0.2, "q0": [0.0] * 7, "a": [[0.0]] * 7, "b": [[0.0]] * 7}
    with pytest.raises(ValueError, match=r"t: expected shape \(N,\)"):
        poekin.excitation_samples(wang, c, [[0.0]])
    with pytest.raises(ValueError, match=r"t\[1\] is not finite"):
        poekin.excitation_samples(wang, c, [0.0, np.inf])
    with pytest.raises(ValueError, match='space: expected "measured" or "model"'):
        poekin.excitation_samples(wang, c, [0.0], space="joint")


def test_at_rest_starts_and_ends_at_rest(wang):
    report = poekin.excite(wang, harmonics=3, iterations=20, starts=2, at_rest=True)
    assert report["at_rest"] is True
    c = report["coefficients"]
    t = np.array([0.0, 1.0 / c["f0"]])
    for space in ("model", "measured"):
        _, qd, qdd = poekin.excitation_samples(wang, c, t, space=space)
        assert np.abs(qd).max() < 1e-12 and np.abs(qdd).max() < 1e-12
    with pytest.raises(ValueError, match="at least 2 harmonics"):
        poekin.excite(wang, harmonics=1, at_rest=True)
