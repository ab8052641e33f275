"""Type stubs of the compiled module poekin._poekin (re-exported by poekin)."""

from os import PathLike
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

ArrayLike = npt.ArrayLike
Frame = Union[str, int, None]

class SpecError(ValueError):
    """A spec that does not parse or validate."""

    path: Optional[str]
    line: Optional[int]
    column: Optional[int]
    field: str
    message: str

class RobotFileError(ValueError):
    """A URDF or dVRK file that cannot be imported."""

    path: str
    line: Optional[int]
    column: Optional[int]
    element: str
    message: str

class IkResult:
    """The outcome of ``Robot.ik``: scalars for one target, arrays for a batch of N."""

    q: np.ndarray
    """Joint values (rad, m): (n,) or (N, n)."""
    converged: Union[bool, np.ndarray]
    position_error: Union[float, np.ndarray]
    """``|p_target - p(q)|`` (m)."""
    orientation_error: Union[float, np.ndarray]
    """Angle of ``R(q)^T R_target`` (rad)."""
    iterations: Union[int, np.ndarray]
    message: Union[str, List[str]]
    """"converged", or why not: unreachable, joint_limits, singular, iteration_cap,
    time_limit, local_minimum."""

class Robot:
    """A robot model: FK, Jacobians, IK and dynamics of any of its frames.

    Poses are 4x4 homogeneous transforms in the base frame (m); joint vectors follow
    ``joint_names`` (rad, or m for prismatic joints). Every method takes one configuration
    ``(n,)`` or a batch ``(N, n)`` and answers in kind.
    """

    @staticmethod
    def from_spec(path: Union[str, PathLike]) -> Robot:
        """Loads and validates a spec file (TOML); raises SpecError."""
    @staticmethod
    def from_toml(text: str, name: Optional[str] = None) -> Robot:
        """Validates spec text; ``name`` names it in messages (default ``<string>``)."""
    @staticmethod
    def from_urdf(
        path: Union[str, PathLike], base: Optional[str] = None, tips: Optional[Sequence[str]] = None
    ) -> Robot:
        """Imports a URDF (the chain from ``base`` to each of ``tips``); raises RobotFileError."""
    @staticmethod
    def from_dvrk(
        arm_json: Union[str, PathLike],
        tool_json: Optional[Union[str, PathLike]] = None,
        ideal_angles: bool = False,
    ) -> Robot:
        """Imports a dVRK arm configuration, optionally with a tool file."""
    @staticmethod
    def shipped(name: str) -> Robot:
        """A robot shipped with poekin (``shipped_robots()``), on its generated code."""
    @property
    def name(self) -> str: ...
    @property
    def file(self) -> str: ...
    @property
    def spec(self) -> str:
        """The spec text (TOML)."""
    @property
    def dof(self) -> int: ...
    @property
    def joint_names(self) -> List[str]: ...
    @property
    def frames(self) -> List[str]: ...
    @property
    def default_frame(self) -> str: ...
    @property
    def lower(self) -> np.ndarray:
        """Lower joint limits (rad or m), (n,)."""
    @property
    def upper(self) -> np.ndarray:
        """Upper joint limits (rad or m), (n,)."""
    @property
    def has_dynamics(self) -> bool: ...
    @property
    def dynamics_parameters(self) -> np.ndarray: ...
    @property
    def dynamics_parameter_names(self) -> List[str]: ...
    def engine(self, frame: Frame = None) -> str:
        """"generated" or "poe": which engine evaluates ``frame``."""
    def fk(
        self,
        q: ArrayLike,
        frame: Frame = None,
        *,
        out: Optional[np.ndarray] = None,
        threads: Optional[int] = None,
    ) -> np.ndarray:
        """Pose of ``frame`` in the base frame: (4, 4), or (N, 4, 4) for a batch."""
    def jacobian(
        self,
        q: ArrayLike,
        frame: Frame = None,
        kind: str = "space",
        order: str = "omega_v",
        *,
        out: Optional[np.ndarray] = None,
        threads: Optional[int] = None,
    ) -> np.ndarray:
        """Jacobian (6, n) for kind "space" or "body", (3, n) for "analytic"; batched (N, ., n)."""
    def fk_jacobian(
        self,
        q: ArrayLike,
        frame: Frame = None,
        kind: str = "space",
        order: str = "omega_v",
        *,
        out: Optional[Tuple[np.ndarray, np.ndarray]] = None,
        threads: Optional[int] = None,
    ) -> Tuple[np.ndarray, np.ndarray]:
        """``(fk(q), jacobian(q))`` in one evaluation; ``out=(T_out, J_out)`` to write into."""
    def ik(
        self,
        target: ArrayLike,
        q0: Optional[ArrayLike] = None,
        method: str = "auto",
        frame: Frame = None,
        *,
        max_iterations: Optional[int] = None,
        restarts: Optional[int] = None,
        threads: Optional[int] = None,
    ) -> IkResult:
        """Inverse kinematics of a (4, 4) target, or of (N, 4, 4) targets."""
    def inverse_dynamics(
        self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike, *, threads: Optional[int] = None
    ) -> np.ndarray:
        """Joint torques (n,) or (N, n)."""
    def regressor(
        self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike, *, threads: Optional[int] = None
    ) -> np.ndarray:
        """Joint-torque regressor (n, p) or (N, n, p)."""
    def gravity(self, q: ArrayLike, *, threads: Optional[int] = None) -> np.ndarray:
        """Gravity torques (n,) or (N, n)."""
    def mass_matrix(self, q: ArrayLike, *, threads: Optional[int] = None) -> np.ndarray:
        """Mass matrix (n, n) or (N, n, n)."""

def identify(
    robot: Robot,
    data: Union[str, PathLike],
    validate: Optional[Union[str, PathLike]] = None,
    *,
    method: str = "all",
    cutoff: float = 5.0,
    torque_filter: str = "parallel",
    csv_space: str = "model",
    rate: float = 200.0,
    trim: int = 200,
    bounds: Optional[Dict[str, Tuple[Optional[float], Optional[float]]]] = None,
    tolerance: float = 1e-9,
    validate_window: Optional[Tuple[int, int]] = None,
) -> Dict[str, Any]:
    """Dynamic parameters from dVRK-format CSV data: the report of ``poekin identify --json``."""

def excite(
    robot: Robot,
    *,
    harmonics: int = 6,
    f0: float = 0.18,
    seed: int = 1,
    iterations: int = 300,
    starts: int = 16,
    samples: Optional[int] = None,
    velocity: Optional[Union[float, ArrayLike]] = None,
    acceleration: Optional[Union[float, ArrayLike]] = None,
    coefficients: Optional[Dict[str, Any]] = None,
    at_rest: bool = False,
) -> Dict[str, Any]:
    """An optimised Fourier excitation trajectory: the report of ``poekin excite --json``."""

def excitation_samples(
    robot: Robot,
    coefficients: Dict[str, Any],
    t: ArrayLike,
    *,
    space: str = "measured",
) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(q, qd, qdd)``, each (N, n), of the excitation at the instants ``t`` (s)."""

def shipped_robots() -> List[str]:
    """Names of the robots shipped with poekin."""
