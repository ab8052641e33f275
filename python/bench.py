"""Per-call and batched times of poekin from Python, and Pinocchio's Python bindings on the same
arm when they are importable (pip install pin). A benchmark, not a test: run it on a quiet
machine, `python python/bench.py`, and read the ratios of one run.

Pinocchio's arm is built from the DH table of psm-spec/psm-classic.toml, so both evaluate the
same kinematics; the script checks that the two poses agree before timing.
"""

import sys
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


def pinocchio_arm():
    """Pinocchio's model of the classic PSM, built from the DH table of
    psm-spec/psm-classic.toml (modified DH: Rx(alpha) Tx(a) Rz(theta) Tz(d) per row, the joint
    about or along z; the fixed tool_tip row a frame), and the tool tip's frame id; or None
    when Pinocchio is not importable."""
    try:
        import pinocchio as pin
        import tomllib
    except ImportError:
        return None
    spec = tomllib.loads((ROOT / "psm-spec" / "psm-classic.toml").read_text())

    def num(x):
        if isinstance(x, str):
            sign = -1.0 if x.startswith("-") else 1.0
            assert x.lstrip("-") == "pi/2", x
            return sign * np.pi / 2
        return float(x)

    def se3(rot, p=(0.0, 0.0, 0.0)):
        return pin.SE3(rot, np.array(p, dtype=float))

    model = pin.Model()
    ids = {"base": 0}
    frame = None
    for row in spec["dh"]["rows"]:
        parent = ids[row["parent"]]
        if row["kind"] == "fixed":
            t = np.array(row["transform"], dtype=float)
            frame = model.addFrame(
                pin.Frame(row["name"], parent, parent, pin.SE3(t[:3, :3], t[:3, 3]), pin.FrameType.OP_FRAME)
            )
            continue
        alpha, a, d = num(row.get("alpha", 0)), num(row.get("a", 0)), num(row.get("d", 0))
        offset = num(row.get("offset", 0))
        theta0, d0 = (offset, d) if row["kind"] == "revolute" else (0.0, d + offset)
        rx = pin.utils.rotate("x", alpha)
        rz = pin.utils.rotate("z", theta0)
        placement = se3(rx) * se3(np.eye(3), (a, 0, 0)) * se3(rz) * se3(np.eye(3), (0, 0, d0))
        jm = pin.JointModelRZ() if row["kind"] == "revolute" else pin.JointModelPZ()
        ids[row["name"]] = model.addJoint(parent, jm, placement, row["name"])
        model.appendBodyToJoint(ids[row["name"]], pin.Inertia.Random(), pin.SE3.Identity())
    return pin, model, model.createData(), frame


def main():
    psm = poekin.Robot.shipped("psm_classic")
    rng = np.random.default_rng(1)
    qs = psm.lower + (psm.upper - psm.lower) * rng.random((1_000_000, 6))
    q = qs[0]
    t = psm.fk(q)
    rows = []
    rows.append(("fk, one call", per_call(lambda: psm.fk(q))))
    rows.append(("fk_jacobian (space), one call", per_call(lambda: psm.fk_jacobian(q))))
    pair = (np.empty((4, 4)), np.empty((6, 6)))
    rows.append(("fk_jacobian (space), one call, out=", per_call(lambda: psm.fk_jacobian(q, out=pair))))
    rows.append(("ik closed form, one call", per_call(lambda: psm.ik(t), number=5000)))
    rows.append(("fk, 10^6 configurations, 1 thread", batch(lambda: psm.fk(qs, threads=1))))
    out = np.empty((len(qs), 4, 4))
    rows.append(("fk, 10^6 configurations, 1 thread, out=", batch(lambda: psm.fk(qs, out=out, threads=1))))
    rows.append(("fk, 10^6 configurations, all cores", batch(lambda: psm.fk(qs))))
    targets = psm.fk(qs[:100_000])
    rows.append(("ik closed form, 10^5 targets, 1 thread", batch(lambda: psm.ik(targets, threads=1), 3)))
    pin_rows = []
    arm = pinocchio_arm()
    if arm is not None:
        pin, model, data, fid = arm
        qp = np.array(q)
        pin.framesForwardKinematics(model, data, qp)
        assert np.abs(data.oMf[fid].homogeneous - t).max() < 1e-9, "not the same arm"

        def both():
            pin.framesForwardKinematics(model, data, qp)
            pin.computeFrameJacobian(model, data, qp, fid, pin.LOCAL_WORLD_ALIGNED)

        pin_rows.append(("Pinocchio fk + frame Jacobian, one call", per_call(both)))
    print(f"poekin {poekin.__version__}, Python {sys.version.split()[0]}, NumPy {np.__version__}")
    for name, s in rows + pin_rows:
        unit = ("µs", 1e6) if s < 1e-3 else ("ms", 1e3)
        print(f"{name:45s} {s * unit[1]:10.2f} {unit[0]}")
    if pin_rows:
        ratio = pin_rows[0][1] / rows[1][1]
        ratio_out = pin_rows[0][1] / rows[2][1]
        print(f"Pinocchio / poekin (fk + Jacobian, one call): {ratio:.2f}x, {ratio_out:.2f}x with out=")


if __name__ == "__main__":
    main()
