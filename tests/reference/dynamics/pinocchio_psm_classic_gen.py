#!/usr/bin/env python3
"""Pinocchio reference dynamics of tests/fixtures/psm_classic_dynamics.toml.

Builds the classic serial dVRK PSM in Pinocchio from the fixture's modified-DH rows, joint
limits and `[dynamics]` bodies (read with tomllib; nothing of poekin is run or read), and
writes tests/reference/dynamics/pinocchio_psm_classic.json with, per state: Pinocchio's
`rnea` torque, `computeJointTorqueRegressor`, `crba` (lower triangle filled), generalized
gravity and `nonLinearEffects`. Checked by tests/pinocchio_dynamics.rs.

Run from the repository root (needs `pip install pin==4.1.0`, Python >= 3.11):

    /tmp/pinvenv/bin/python tests/reference/dynamics/pinocchio_psm_classic_gen.py

Modelling choices, each the one the fixture's text states:
- Modified DH (Craig): a row's placement in its parent's frame is
  RotX(alpha) TransX(a) RotZ(theta0) TransZ(d0), then the joint turns about (revolute) or
  slides along (prismatic) its own z axis by q. A revolute row's `offset` is theta0, a
  prismatic row's `offset` is added to d0 (the fixture's `d`, 0 for the insertion).
- Each body hangs on the joint of the DH row its `frame` names; Pinocchio's joint frame is
  that row's DH frame. Its `com` is in that frame, its tensor about the COM in that frame's
  axes (`inertia_about = "com"`; anything else is refused).
- The fixture has no `[[dynamics.axes]]` (friction, armature, springs); the script refuses a
  fixture with them, since Pinocchio's rnea has no such terms.
- The fixed row `tool_tip` carries no body and does not enter the dynamics.
"""

import ast
import datetime
import json
import math
import operator
import os
import sys
import tomllib

import numpy as np
import pinocchio as pin

FIXTURE = "tests/fixtures/psm_classic_dynamics.toml"
OUT = "tests/reference/dynamics/pinocchio_psm_classic.json"
# Pinocchio's order of Inertia::toDynamicParameters (about the joint frame origin, in its axes).
PARAM_ORDER = ["m", "mc_x", "mc_y", "mc_z", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz"]

_OPS = {
    ast.Add: operator.add,
    ast.Sub: operator.sub,
    ast.Mult: operator.mul,
    ast.Div: operator.truediv,
}


def number(x, where):
    """A TOML number or an angle expression such as "pi/2", "-pi/2", "3*pi/4"."""
    if isinstance(x, (int, float)):
        return float(x)
    if not isinstance(x, str):
        sys.exit(f"{FIXTURE}: {where}: expected a number or an expression, got {x!r}")

    def ev(n):
        if isinstance(n, ast.Expression):
            return ev(n.body)
        if isinstance(n, ast.Constant) and isinstance(n.value, (int, float)):
            return float(n.value)
        if isinstance(n, ast.Name) and n.id == "pi":
            return math.pi
        if isinstance(n, ast.UnaryOp) and isinstance(n.op, ast.USub):
            return -ev(n.operand)
        if isinstance(n, ast.BinOp) and type(n.op) in _OPS:
            return _OPS[type(n.op)](ev(n.left), ev(n.right))
        sys.exit(f"{FIXTURE}: {where}: unsupported expression {x!r}")

    return ev(ast.parse(x, mode="eval"))


def rot_x(a):
    return pin.SE3(pin.utils.rotate("x", a), np.zeros(3))


def rot_z(a):
    return pin.SE3(pin.utils.rotate("z", a), np.zeros(3))


def trans(x, y, z):
    return pin.SE3(np.eye(3), np.array([x, y, z]))


def build(spec):
    joints = spec["joints"]
    dh = spec["dh"]
    if dh.get("convention") != "modified":
        sys.exit(f"{FIXTURE}: dh.convention: only 'modified' is handled here")
    dyn = spec["dynamics"]
    if dyn.get("axes"):
        sys.exit(f"{FIXTURE}: dynamics.axes: joint terms have no Pinocchio rnea counterpart")
    model = pin.Model()
    model.name = spec["robot"]
    ids = {"base": 0}
    order = []  # joint names in Pinocchio's velocity order
    for k, row in enumerate(dh["rows"]):
        where = f"dh.rows[{k}] ({row['name']})"
        kind = row["kind"]
        if kind == "fixed":
            continue  # tool_tip: no body, no joint
        alpha = number(row.get("alpha", 0), where + ".alpha")
        a = number(row.get("a", 0), where + ".a")
        d = number(row.get("d", 0), where + ".d")
        offset = number(row.get("offset", 0), where + ".offset")
        theta0, d0 = (offset, d) if kind == "revolute" else (0.0, d + offset)
        drive = row["drive"]
        if len(drive) != 1 or list(drive.values())[0] != 1:
            sys.exit(f"{where}.drive: only a single joint with gain 1 is handled here")
        (jname,) = drive.keys()
        placement = rot_x(alpha) * trans(a, 0, 0) * rot_z(theta0) * trans(0, 0, d0)
        jm = pin.JointModelRZ() if kind == "revolute" else pin.JointModelPZ()
        ids[row["name"]] = model.addJoint(ids[row["parent"]], jm, placement, row["name"])
        order.append(jname)
    # Pinocchio's joints come in DH-row order; they must be the spec's joint order.
    if order != [j["name"] for j in joints]:
        sys.exit(f"{FIXTURE}: DH rows drive joints in the order {order}, not the joints' order")
    for k, b in enumerate(dyn["bodies"]):
        where = f"dynamics.bodies[{k}] ({b['frame']})"
        if b.get("inertia_about", "com") != "com":
            sys.exit(f"{where}.inertia_about: only 'com' is handled here")
        i = b["inertia"]
        g = lambda key: float(i.get(key, 0.0))  # noqa: E731
        tensor = np.array(
            [
                [g("xx"), g("xy"), g("xz")],
                [g("xy"), g("yy"), g("yz")],
                [g("xz"), g("yz"), g("zz")],
            ]
        )
        inertia = pin.Inertia(float(b["mass"]), np.array(b["com"], dtype=float), tensor)
        model.appendBodyToJoint(ids[b["frame"]], inertia, pin.SE3.Identity())
    model.gravity.linear = np.array(dyn["gravity"], dtype=float)
    lower = np.array([j["lower"] for j in joints], dtype=float)
    upper = np.array([j["upper"] for j in joints], dtype=float)
    return model, lower, upper


def states(lower, upper):
    """(label, q, qd, qdd): the bench's fixed state, the limits, rest states and random ones."""
    n = len(lower)
    rng = np.random.default_rng(20261216)
    out = [
        (
            "psm_dynamics.cpp fixed state",
            np.array([0.3, -0.2, 0.12, 0.7, 0.4, 0.5]),
            np.array([0.5, -0.4, 0.1, 1.0, -0.7, 0.3]),
            np.array([1.0, 0.5, -0.2, -1.0, 0.4, 0.8]),
        ),
        ("q = 0, at rest", np.zeros(n), np.zeros(n), np.zeros(n)),
        ("q = upper limits", upper.copy(), rng.uniform(-2, 2, n), rng.uniform(-2, 2, n)),
        ("q = lower limits", lower.copy(), rng.uniform(-2, 2, n), rng.uniform(-2, 2, n)),
    ]
    for k in range(4):
        out.append((f"random, qd = 0 ({k})", rng.uniform(lower, upper), np.zeros(n), rng.uniform(-2, 2, n)))
    out.append(("random, qdd = 0", rng.uniform(lower, upper), rng.uniform(-2, 2, n), np.zeros(n)))
    out.append(("random, qd = 0 and qdd = 0", rng.uniform(lower, upper), np.zeros(n), np.zeros(n)))
    for k in range(10):
        out.append((f"random ({k})", rng.uniform(lower, upper), rng.uniform(-2, 2, n), rng.uniform(-2, 2, n)))
    return out


def dumps(doc):
    """JSON with one line per list of numbers (and per matrix row): readable diffs, no float
    rounding (Python's repr round-trips)."""

    def enc(x, indent):
        pad = " " * indent
        if isinstance(x, dict):
            items = [f'{pad} {json.dumps(k)}: {enc(v, indent + 1).lstrip()}' for k, v in x.items()]
            return pad + "{\n" + ",\n".join(items) + "\n" + pad + "}"
        if isinstance(x, list) and x and isinstance(x[0], list):
            rows = [pad + " " + json.dumps(r) for r in x]
            return pad + "[\n" + ",\n".join(rows) + "\n" + pad + "]"
        if isinstance(x, list) and x and isinstance(x[0], dict):
            return pad + "[\n" + ",\n".join(enc(v, indent + 1) for v in x) + "\n" + pad + "]"
        return pad + json.dumps(x)

    return enc(doc, 0) + "\n"


def main():
    with open(FIXTURE, "rb") as f:
        spec = tomllib.load(f)
    model, lower, upper = build(spec)
    data = model.createData()
    names = [model.names[j] for j in range(1, model.njoints)]
    param_names = [f"{b}.{p}" for b in names for p in PARAM_ORDER]
    pi = np.concatenate([model.inertias[j].toDynamicParameters() for j in range(1, model.njoints)])
    out_states = []
    worst = 0.0
    for label, q, v, a in states(lower, upper):
        tau = pin.rnea(model, data, q, v, a).copy()
        y = pin.computeJointTorqueRegressor(model, data, q, v, a).copy()
        m = pin.crba(model, data, q).copy()
        m = np.triu(m) + np.triu(m, 1).T  # crba fills the upper triangle only
        grav = pin.computeGeneralizedGravity(model, data, q).copy()
        nle = pin.nonLinearEffects(model, data, q, v).copy()
        # Pinocchio against itself: Y pi = tau and M a + nle = tau, to rounding.
        worst = max(worst, np.abs(y @ pi - tau).max(), np.abs(m @ a + nle - tau).max())
        out_states.append(
            {
                "label": label,
                "q": q.tolist(),
                "qd": v.tolist(),
                "qdd": a.tolist(),
                "tau": tau.tolist(),
                "regressor": y.tolist(),
                "mass_matrix": m.tolist(),
                "gravity": grav.tolist(),
                "nonlinear_effects": nle.tolist(),
            }
        )
    if worst > 1e-12:
        sys.exit(f"Pinocchio is not self-consistent on this model: {worst:e}")
    doc = {
        "provenance": {
            "source": "Pinocchio (pip package `pin`), built independently of poekin from "
            + FIXTURE
            + " (modified-DH rows, joint limits, bodies about their COM)",
            "pinocchio_version": pin.__version__,
            "numpy_version": np.__version__,
            "python_version": sys.version.split()[0],
            "script": "tests/reference/dynamics/pinocchio_psm_classic_gen.py",
            "date_utc": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d"),
            "self_check_max_abs": worst,
            "states": "numpy default_rng(20261216): q uniform within the limits, qd and qdd "
            "uniform in [-2, 2]; plus the fixed state of benches/pinocchio/psm_dynamics.cpp, "
            "q = 0 at rest and q at both limits",
        },
        "units": "rad, m, s; N m (revolute), N (prismatic); kg, kg m, kg m^2",
        "joints": [j["name"] for j in spec["joints"]],
        "gravity": list(model.gravity.linear),
        "mass_matrix_note": "crba's upper triangle, mirrored",
        "parameter_order": "per body (Pinocchio joint), Inertia.toDynamicParameters(): "
        "[m, m c_x, m c_y, m c_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz], first moment and tensor "
        "about the joint frame origin in the joint frame's axes",
        "parameter_names": param_names,
        "parameters": pi.tolist(),
        "states": out_states,
    }
    os.makedirs(os.path.dirname(OUT), exist_ok=True)
    with open(OUT, "w") as f:
        f.write(dumps(doc))
    print(f"wrote {OUT}: {len(out_states)} states; Pinocchio self-check {worst:.2e}")
    print("fixed-state tau:", out_states[0]["tau"])


if __name__ == "__main__":
    main()
