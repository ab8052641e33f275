"""Conversions between NumPy poses and ``PyKDL.Frame``, for code that holds KDL frames (as the
dVRK's ``crtk`` Python clients do). Importing this module does not need PyKDL; the functions
raise ``ImportError`` when it is missing."""

from __future__ import annotations

from typing import Any

import numpy as np


def _kdl() -> Any:
    import PyKDL  # noqa: PLC0415 (optional dependency, imported on use)

    return PyKDL


def to_frame(t: Any) -> Any:
    """A ``PyKDL.Frame`` from a 4x4 homogeneous transform (m)."""
    kdl = _kdl()
    t = np.asarray(t, dtype=float)
    r = kdl.Rotation(*t[:3, :3].reshape(9).tolist())
    return kdl.Frame(r, kdl.Vector(*t[:3, 3].tolist()))


def from_frame(frame: Any) -> np.ndarray:
    """The 4x4 homogeneous transform (m) of a ``PyKDL.Frame``."""
    t = np.eye(4)
    for i in range(3):
        for j in range(3):
            t[i, j] = frame.M[i, j]
        t[i, 3] = frame.p[i]
    return t
