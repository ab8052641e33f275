"""An excitation trajectory for the reference paper's PSM, sampled at 200 Hz in the robot's own
joint space, its torques from the model, and the parameters identified back from them
(python examples/python/excitation.py; a small optimiser budget, so that it runs in seconds).
"""

import tempfile
from pathlib import Path

import numpy as np

import poekin

root = Path(__file__).resolve().parents[2]
psm = poekin.Robot.from_spec(root / "psm-spec" / "psm-dynamics.toml")
report = poekin.excite(psm, harmonics=3, f0=0.18, iterations=60, starts=4)
print(f"condition {report['condition_start']:.1f} -> {report['condition']:.1f}, "
      f"within limits: {report['within_limits']}")
t = np.arange(0, 2 / report["f0"], 1 / 200)  # two periods
q, qd, qdd = poekin.excitation_samples(psm, report["coefficients"], t, space="model")
tau = psm.inverse_dynamics(q, qd, qdd)  # what the arm would need, N m and N
with tempfile.TemporaryDirectory() as d:
    data = Path(d) / "run.csv"  # the reference package's format: q, qd, tau per line
    np.savetxt(data, np.hstack([q, qd, tau]), delimiter=",", fmt="%.17g")
    fit = poekin.identify(psm, data, method="ols", cutoff=0.0, torque_filter="off", trim=10)
errors = ", ".join(f"{e:.1e}" for e in fit["methods"][0]["train_rms"])
print(f"OLS relative RMS torque error per joint: {errors}")
