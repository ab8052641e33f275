"""Shared by the Python tests: the repository root, the reference vectors, seeded samples."""

import json
from pathlib import Path

import numpy as np
import pytest

import poekin

ROOT = Path(__file__).resolve().parents[2]
REFERENCE = ROOT / "tests" / "reference"


def reference(name):
    """A file of independent reference vectors (tests/reference/README.md names the source)."""
    return json.loads((REFERENCE / name).read_text())


def cli_binary():
    """The newest `poekin` binary under target/ (CI builds it in `cargo test`), to compare
    the Python API's reports with the CLI's; the calling test is skipped without one."""
    found = [p for p in (ROOT / "target" / b / "poekin" for b in ("release", "debug")) if p.exists()]
    if not found:
        pytest.skip("no poekin binary under target/ to compare with (cargo build)")
    return max(found, key=lambda p: p.stat().st_mtime)


def within_limits(robot, count, seed):
    """`count` configurations uniformly within the limits (continuous joints in [-pi, pi])."""
    rng = np.random.default_rng(seed)
    lo = np.where(np.isfinite(robot.lower), robot.lower, -np.pi)
    hi = np.where(np.isfinite(robot.upper), robot.upper, np.pi)
    return lo + (hi - lo) * rng.random((count, robot.dof))


@pytest.fixture(scope="session")
def classic():
    return poekin.Robot.shipped("psm_classic")


@pytest.fixture(scope="session")
def classic_runtime():
    """The same arm on the runtime engine: its spec text edited by one comment line, so no
    compiled-in code matches it."""
    text = (ROOT / "psm-spec" / "psm-classic.toml").read_text() + "\n# edited\n"
    return poekin.Robot.from_toml(text, name="psm-classic-edited.toml")
