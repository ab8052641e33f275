"""The PSM in ten lines: FK, Jacobian, IK, a batch (python examples/python/psm_quickstart.py)."""

import numpy as np

import poekin

psm = poekin.Robot.shipped("psm_classic")  # the dVRK's serial PSM, on its generated code
q = np.array([0.3, -0.2, 0.12, 0.7, 0.4, 0.5])  # rad, rad, m, rad, rad, rad
T = psm.fk(q)  # (4, 4): tool tip (measured_cp) in the base frame, m
J = psm.jacobian(q, kind="body", order="v_omega")  # (6, 6), [linear; angular] as crtk has it
r = psm.ik(T)  # the closed form
print("tool tip at", T[:3, 3], "m; IK back to q:", r.converged, np.abs(r.q - q).max())

qs = q + 0.05 * np.random.default_rng(0).standard_normal((100_000, 6))
qs = np.clip(qs, psm.lower, psm.upper)
poses = psm.fk(qs)  # (100000, 4, 4), the GIL released
batch = psm.ik(poses)  # one IkResult of arrays
print(f"{batch.converged.mean():.1%} of {len(qs)} targets solved")
