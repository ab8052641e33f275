"""Inverse dynamics, the regressor and the mass matrix of the reference paper's PSM
(python examples/python/dynamics.py)."""

from pathlib import Path

import numpy as np

import poekin

root = Path(__file__).resolve().parents[2]
psm = poekin.Robot.from_spec(root / "psm-spec" / "psm-dynamics.toml")
n = psm.dof
q, qd, qdd = np.full(n, 0.1), np.full(n, 0.2), np.full(n, -0.3)
tau = psm.inverse_dynamics(q, qd, qdd)  # (n,), N m and N
y = psm.regressor(q, qd, qdd)  # (n, p): tau = y @ psm.dynamics_parameters
print("tau:", tau)
print("Y pi - tau:", np.abs(y @ psm.dynamics_parameters - tau).max())
print("M(q) eigenvalues:", np.linalg.eigvalsh(psm.mass_matrix(q)))
