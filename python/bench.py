"""Per-call and batched times of poekin from Python, and Pinocchio's Python bindings on the same
arm when they are importable (pip install pin). A benchmark, not a test: run it on a quiet
machine, `python python/bench.py`, and read the ratios of one run.

Pinocchio's arm is built from the classic PSM's URDF as poekin exports it (`poekin export
urdf psm-spec/psm-classic.toml`), so both evaluate the same kinematics; the script checks that
the two poses agree before timing.
"""

import subprocess
import sys
import tempfile
import timeit
from pathlib import Path

import numpy as np

import poekin

ROOT = Path(__file__).resolve().parents[1]


def per_call(f, number=20000, repeat=7):
    """Median seconds per call of ``f`` over ``repeat`` rounds of ``number`` calls."""
    return float(np.median(timeit.repeat(f, number=number, repeat=repeat))) / number


def batch(f, repeat=5):
    return float(np.median(timeit.repeat(f, number=1, repeat=repeat)))


def pinocchio_arm(q):
    """Pinocchio's model of the classic PSM and the tool tip's frame id, or None."""
    try:
        import pinocchio as pin
    except ImportError:
        return None
    exe = ROOT / "target" / "release" / "poekin"
    if not exe.exists():
        print("(no target/release/poekin to export the URDF: cargo build --release)")
        return None
    urdf = subprocess.run(
        [str(exe), "export", "urdf", str(ROOT / "psm-spec" / "psm-classic.toml")],
        capture_output=True, text=True, check=True,
    ).stdout
    with tempfile.NamedTemporaryFile("w", suffix=".urdf", delete=False) as f:
        f.write(urdf)
    model = pin.buildModelFromUrdf(f.name)
    return pin, model, model.createData(), model.getFrameId("tool_tip")


def main():
    psm = poekin.Robot.shipped("psm_classic")
    rng = np.random.default_rng(1)
    qs = psm.lower + (psm.upper - psm.lower) * rng.random((1_000_000, 6))
    q = qs[0]
    t = psm.fk(q)
    rows = []
    rows.append(("fk, one call", per_call(lambda: psm.fk(q))))
    rows.append(("fk_jacobian (space), one call", per_call(lambda: psm.fk_jacobian(q))))
    rows.append(("ik closed form, one call", per_call(lambda: psm.ik(t), number=5000)))
    rows.append(("fk, 10^6 configurations, 1 thread", batch(lambda: psm.fk(qs, threads=1))))
    rows.append(("fk, 10^6 configurations, all cores", batch(lambda: psm.fk(qs))))
    targets = psm.fk(qs[:100_000])
    rows.append(("ik closed form, 10^5 targets, 1 thread", batch(lambda: psm.ik(targets, threads=1), 3)))
    pin_rows = []
    arm = pinocchio_arm(q)
    if arm is not None:
        pin, model, data, fid = arm
        qp = np.array(q)
        if model.nq != 6:
            print(f"(Pinocchio sees nq = {model.nq}: the export repeats joints as mimic joints; skipped)")
        else:
            pin.framesForwardKinematics(model, data, qp)
            assert np.abs(data.oMf[fid].homogeneous - t).max() < 1e-9

            def both():
                pin.framesForwardKinematics(model, data, qp)
                pin.computeFrameJacobian(model, data, qp, fid, pin.LOCAL_WORLD_ALIGNED)

            pin_rows.append(("Pinocchio fk + frame Jacobian, one call", per_call(both)))
    print(f"poekin {poekin.__version__}, Python {sys.version.split()[0]}, NumPy {np.__version__}")
    for name, s in rows + pin_rows:
        unit = ("µs", 1e6) if s < 1e-3 else ("ms", 1e3)
        print(f"{name:45s} {s * unit[1]:10.2f} {unit[0]}")
    if pin_rows:
        print(f"Pinocchio / poekin (fk + Jacobian, one call): {pin_rows[0][1] / rows[1][1]:.2f}x")


if __name__ == "__main__":
    main()
