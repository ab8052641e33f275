"""A dVRK arm from its own configuration files, and its runtime kinematics checked against the
shipped one (python examples/python/dvrk_import.py)."""

from pathlib import Path

import numpy as np

import poekin

share = Path(__file__).resolve().parents[2] / "tests" / "fixtures" / "dvrk"
arm = poekin.Robot.from_dvrk(share / "PSM_Si.json", share / "LARGE_NEEDLE_DRIVER_420006.json")
print(arm, "runs on", arm.engine("tool_tip"))
shipped = poekin.Robot.shipped("psm_si")
q = np.array([0.1, -0.2, 0.1, 0.3, 0.2, -0.1])
print("largest difference to the shipped PSM Si:", np.abs(arm.fk(q, "tool_tip") - shipped.fk(q)).max())
