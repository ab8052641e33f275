"""Identification through the Python API on the synthetic ground truth of the Rust tests
(tests/identify_support/mod.rs), rebuilt here step for step: the PSM of psm-dynamics.toml with
its known parameters along the same seeded 6-harmonic Fourier excitation (SplitMix64 seeds
2019 and 7, f0 = 0.18 Hz, 200 Hz), torques by the model's inverse dynamics, written in the dVRK
logging format (wrist in dVRK joint space through the tool matrix of the reference sheet). As
in the Rust test `the_csv_path_recovers_the_base_parameters_within_the_filter_error`, the fit
must explain the torques to 1e-6 and predict a run it has not seen."""

import numpy as np
import pytest

import poekin
from conftest import ROOT

F0, HARMONICS, RATE = 0.18, 6, 200.0
# tests/reference/dynamics/wang_psm_dynamics.md: [wrist_pitch, wrist_yaw, jaw] = M [q5, q6, q7].
TOOL = np.array([[1.0186, 0.0, 0.0], [-0.8306, 0.6089, 0.6089], [0.0, -1.2177, 1.2177]])
MASK = (1 << 64) - 1


class SplitMix64:
    """poekin::sample::SplitMix64, bit for bit."""

    def __init__(self, seed):
        self.state = seed & MASK

    def next_u64(self):
        self.state = (self.state + 0x9E3779B97F4A7C15) & MASK
        z = self.state
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & MASK
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & MASK
        return z ^ (z >> 31)

    def next_f64(self):
        return (self.next_u64() >> 11) / float(1 << 53)


def excitation(robot, seed, fraction):
    """`Excitation::new`: amplitudes within `fraction` of each joint's half range."""
    n, lo, hi = robot.dof, robot.lower, robot.upper
    rng = SplitMix64(seed)
    a, b = np.zeros((n, HARMONICS)), np.zeros((n, HARMONICS))
    for i in range(n):
        budget = fraction * (hi[i] - lo[i]) / 2.0
        for k in range(HARMONICS):
            w = 2.0 * np.pi * (k + 1) * F0
            a[i, k] = budget * w / (2.0 * HARMONICS) * (2.0 * rng.next_f64() - 1.0)
            b[i, k] = budget * w / (2.0 * HARMONICS) * (2.0 * rng.next_f64() - 1.0)
    return 0.5 * (lo + hi), a, b


def simulate(robot, ex, seconds):
    """`simulate`: exact q, qd, qdd at 200 Hz and tau by inverse dynamics (model coordinates)."""
    q0, a, b = ex
    t = np.arange(int(round(seconds * RATE))) / RATE
    w = 2.0 * np.pi * F0 * np.arange(1, HARMONICS + 1)
    s, c = np.sin(np.outer(t, w)), np.cos(np.outer(t, w))
    q = q0 + s @ (a / w).T - c @ (b / w).T
    qd = c @ a.T + s @ b.T
    qdd = -s @ (a * w).T + c @ (b * w).T
    return q, qd, robot.inverse_dynamics(q, qd, qdd)


def dvrk_rows(q, qd, tau):
    """`dvrk_csv` without noise: the wrist's q, qd through M, its torques through M^-T."""
    q, qd, tau = q.copy(), qd.copy(), tau.copy()
    q[:, 4:7] = q[:, 4:7] @ TOOL.T
    qd[:, 4:7] = qd[:, 4:7] @ TOOL.T
    tau[:, 4:7] = tau[:, 4:7] @ np.linalg.inv(TOOL)
    return np.hstack([q, qd, tau])


@pytest.fixture(scope="module")
def wang():
    return poekin.Robot.from_spec(ROOT / "psm-spec" / "psm-dynamics.toml")


def test_the_rust_tests_ground_truth_is_recovered(wang, tmp_path):
    train, valid = tmp_path / "train.csv", tmp_path / "valid.csv"
    run = simulate(wang, excitation(wang, 2019, 0.4), 30.0)
    np.savetxt(train, dvrk_rows(*run), delimiter=",", fmt="%.17g")
    np.savetxt(valid, dvrk_rows(*simulate(wang, excitation(wang, 7, 0.4), 15.0)), delimiter=",", fmt="%.17g")
    report = poekin.identify(
        wang, train, valid, method="all", cutoff=5.0, torque_filter="off", csv_space="measured"
    )
    assert report["train"]["samples"] == 6000 - 400  # 200 trimmed at each end
    methods = {m["method"]: m for m in report["methods"]}
    for name in ("ols", "wls"):
        m = methods[name]
        # The Rust test's bound: torques explained to 1e-6 (the filter and the 5-point
        # acceleration are the only errors), and a run from another seed predicted as well.
        assert max(m["train_rms"]) < 1e-6, (name, m["train_rms"])
        assert max(m["validation_rms"]) < 1e-5, (name, m["validation_rms"])
    # The physically consistent fit of noise-free data from a consistent model: as good.
    c = methods["consistent"]
    assert c["verification"]["feasible"], c["verification"]
    assert max(c["validation_rms"]) < 1e-4, c["validation_rms"]
    # The same run in the model's coordinates (the reference package's logging) gives the
    # same base parameters: the coupling round trip is exact to the filter's error.
    model_file = tmp_path / "model.csv"
    np.savetxt(model_file, np.hstack(run), delimiter=",", fmt="%.17g")
    again = poekin.identify(wang, model_file, method="ols", cutoff=5.0, torque_filter="off")
    ours = np.array([p["value"] for p in methods["ols"]["parameters"]])
    theirs = np.array([p["value"] for p in again["methods"][0]["parameters"]])
    assert [p["name"] for p in again["methods"][0]["parameters"]] == [
        p["name"] for p in methods["ols"]["parameters"]
    ]
    assert np.linalg.norm(ours - theirs) <= 1e-6 * np.linalg.norm(ours)
