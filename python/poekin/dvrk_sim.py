"""An adapter to the kinematics protocol of the dVRK simulators.

The simulators built on ``jhu-dvrk/dvrk_simulator_base`` call a kinematics object through a
small duck-typed protocol (``kinematics_contract.py`` and ``types.py`` there): ``solve_ik(target,
seed=None)`` with a target pose given as ``position`` (3,) in m and ``orientation`` (3, 3), and
a result with ``position`` (the joint vector), ``success``, ``iterations``, ``position_error``,
``orientation_error`` and ``message``. This module speaks it without depending on that package.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Optional

import numpy as np

from ._poekin import Robot


@dataclass(frozen=True)
class Pose:
    """A pose as the simulators pass it: ``position`` (3,) in m, ``orientation`` (3, 3)."""

    position: np.ndarray
    orientation: np.ndarray

    def matrix(self) -> np.ndarray:
        """The 4x4 homogeneous transform."""
        t = np.eye(4)
        t[:3, :3] = np.asarray(self.orientation, dtype=float).reshape(3, 3)
        t[:3, 3] = np.asarray(self.position, dtype=float).reshape(3)
        return t


@dataclass(frozen=True)
class IkSolution:
    """The protocol's IK result: ``position`` is the joint vector (rad, m)."""

    position: np.ndarray
    success: bool
    iterations: int
    position_error: float
    orientation_error: float
    message: str


def _matrix(target: Any) -> np.ndarray:
    """A 4x4 array from a (4, 4) array or anything with ``position`` and ``orientation``."""
    if hasattr(target, "position") and hasattr(target, "orientation"):
        return Pose(np.asarray(target.position), np.asarray(target.orientation)).matrix()
    return np.asarray(target, dtype=float)


class KinematicsAdapter:
    """A ``poekin.Robot`` frame behind the simulators' kinematics protocol.

    ``method`` is passed to ``Robot.ik`` ("auto": the closed form where the arm has the PSM
    structure).
    """

    def __init__(self, robot: Robot, frame: Optional[str] = None, method: str = "auto"):
        self.robot = robot
        self.frame = frame
        self.method = method

    @property
    def joint_names(self) -> list:
        return self.robot.joint_names

    def forward(self, joints: Any) -> Pose:
        """The pose of the frame at ``joints``."""
        t = self.robot.fk(joints, frame=self.frame)
        return Pose(position=t[:3, 3].copy(), orientation=t[:3, :3].copy())

    def solve_ik(self, target: Any, seed: Any = None) -> IkSolution:
        """IK of ``target`` (a ``Pose``-like object or a 4x4 array), nearest ``seed``."""
        r = self.robot.ik(_matrix(target), q0=seed, method=self.method, frame=self.frame)
        return IkSolution(
            position=r.q,
            success=bool(r.converged),
            iterations=int(r.iterations),
            position_error=float(r.position_error),
            orientation_error=float(r.orientation_error),
            message=r.message,
        )
