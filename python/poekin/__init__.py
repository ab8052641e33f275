"""poekin: exact robot kinematics and dynamics in product-of-exponentials form.

A thin Python layer over the Rust library (https://github.com/poekin/poekin): NumPy arrays in
and out, one configuration or a batch per call, the GIL released for batches.

>>> import poekin
>>> psm = poekin.Robot.shipped("psm_classic")
>>> T = psm.fk([0.3, -0.2, 0.12, 0.7, 0.4, 0.5])   # (4, 4), tool tip in the base frame, m
>>> J = psm.jacobian([0.3, -0.2, 0.12, 0.7, 0.4, 0.5], kind="body")   # (6, 6), [omega; v]

Conventions: poses are 4x4 homogeneous transforms in the robot's base frame (m); joint
vectors follow ``Robot.joint_names`` (rad, or m for prismatic joints); twists and Jacobian
rows are ``[omega; v]`` unless ``order="v_omega"`` is asked for (crtk and the dVRK order them
``[linear; angular]``).
"""

from ._poekin import (
    IkResult,
    Robot,
    RobotFileError,
    SpecError,
    __version__,
    excitation_samples,
    excite,
    identify,
    shipped_robots,
)
from . import dvrk_sim, kdl

__all__ = [
    "IkResult",
    "Robot",
    "RobotFileError",
    "SpecError",
    "__version__",
    "dvrk_sim",
    "excitation_samples",
    "excite",
    "identify",
    "kdl",
    "shipped_robots",
]
