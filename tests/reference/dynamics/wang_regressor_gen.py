#!/usr/bin/env python3
"""Regressor values of the reference paper's PSM model, computed by the paper's own package.

Writes tests/reference/dynamics/wang_regressor_public.json: the full regressor H (7 x 115, the
package's parameter order `bary_params`) of Wang et al. 2019's PSM model, evaluated at seeded
pseudo-random states, plus the package's base-parameter selection. poekin's code is not used
here; tests/wang_regressor.rs compares poekin's regressors with these values.

The model is built by the package itself: this script executes the notebook cell of
`main_psm.ipynb` that defines the PSM (the cell calling `RobotDef(dh, ...)`, branch
model_name = 'psm'), then the package's `Geometry` and `Dynamics` classes, unchanged. The package
is Python 2.7 code; to run it under Python 3 this script only
  * puts the package's root, `dynamics/` and `kinematics/` on sys.path (its implicit relative
    imports `from dynamics import Dynamics`, `from geometry import Geometry`),
  * compiles kinematics/geometry.py with its one Python-2 print statement (`print arg,`, in the
    dead `if verbose:` branch; verbose = False) rewritten as `print(arg, end=' ')`, and without
    `sympy.simplify` of the velocities of frames that carry no link inertia (10..16): Dynamics
    never reads them, and simplifying them is most of the build time,
  * stubs kinematics/frame_drawer.py (matplotlib plotting only, never called here),
  * provides `scipy.hstack` (removed from SciPy; it was numpy.hstack) for dynamics/dyn_param_dep.py,
  * seeds numpy's global generator before `Dynamics` (its base-parameter QR draws random samples).
Evaluation: the package's symbolic H is lambdified with mpmath at 40 digits (and with numpy as a
cross-check) at each state; sign(0) = 0 in both.

Usage: python3 wang_regressor_gen.py PACKAGE_DIR OUT_JSON [--cache MODEL.pkl]
  PACKAGE_DIR  a checkout of the GitHub repository WPI-AIM/dvrk_dynamics_identification
  --cache      pickle of the built symbolic model (building takes ~10-20 min of SymPy)
Needs: sympy, numpy, scipy, mpmath, cloudpickle (pip).
"""

import argparse
import datetime
import hashlib
import json
import os
import pickle
import platform
import subprocess
import sys
import types

SCRIPT = "tests/reference/dynamics/wang_regressor_gen.py"
SEED = 20190704
N_STATES = 12
# States whose velocity is exactly zero (Coulomb columns: sign(0) = 0).
ZERO_QD_STATES = (3, 8)
# A state with qd6 == qd7 != 0: the coupled-friction coordinate qm7 - qm6 has zero rate there.
EQUAL_Q67_STATE = 5

# Joint limits of psm-spec/psm-dynamics.toml (q1 rad, q2 rad, q3 m, q4 rad, q5..q7 motor rad).
LOWER = [-1.588, -0.925025, 0.0, -4.53786, -1.3708, -1.6, -1.6]
UPPER = [1.588, 0.925025, 0.24, 4.53786, 1.3708, 1.6, 1.6]
# Velocity / acceleration bounds (rad/s, m/s; rad/s^2, m/s^2): realistic for the dVRK PSM.
QD_MAX = [1.0, 1.0, 0.15, 2.0, 2.0, 2.0, 2.0]
QDD_MAX = [3.0, 3.0, 0.5, 5.0, 5.0, 5.0, 5.0]


def load_package(pkg):
    import numpy
    import scipy

    if not hasattr(scipy, "hstack"):
        scipy.hstack = numpy.hstack
    for sub in ("", "kinematics", "dynamics"):
        sys.path.insert(0, os.path.join(pkg, sub))
    stub = types.ModuleType("frame_drawer")
    stub.FrameDrawer = None
    sys.modules["frame_drawer"] = stub
    path = os.path.join(pkg, "kinematics", "geometry.py")
    src = open(path).read()
    py2 = "print arg,"
    assert src.count(py2) == 1, "geometry.py is not the expected version"
    src = src.replace(py2, "print(arg, end=' ')")
    # Speed only: the velocities of frames without link inertia (10..16) are never used by
    # Dynamics (its energies sum over use_inertia frames), so they are not simplified.
    for line in ("self.v_cw[num] = sympy.simplify(v_cw)",
                 "self.w_b[num] = sympy.simplify(so32vec(self.R[num].transpose() * dR))"):
        assert src.count(line) == 1, "geometry.py is not the expected version"
        lhs, rhs = line.split(" = ", 1)
        arg = rhs[len("sympy.simplify("):-1]
        src = src.replace(line, "%s = %s if self.rbt_df.use_inertia[num] else %s" % (lhs, rhs, arg))
    geometry = types.ModuleType("geometry")
    geometry.__file__ = path
    exec(compile(src, path, "exec"), geometry.__dict__)
    sys.modules["geometry"] = geometry
    import dynamics as dynamics_mod  # dynamics/dynamics.py (dynamics/ is first on the path)
    import robot_def

    return robot_def, geometry, dynamics_mod


def psm_cell(pkg):
    nb = json.load(open(os.path.join(pkg, "main_psm.ipynb")))
    hits = [
        (i, "".join(c["source"]))
        for i, c in enumerate(nb["cells"])
        if c["cell_type"] == "code" and "RobotDef(dh" in "".join(c["source"])
    ]
    assert len(hits) == 1, "expected one model cell in main_psm.ipynb"
    return hits[0]


def run_cell(pkg, robot_def):
    """Executes the package's PSM model cell; returns (index, source, its namespace)."""
    import numpy as np
    import sympy

    index, src = psm_cell(pkg)
    ns = {
        "sympy": sympy,
        "np": np,
        "RobotDef": robot_def.RobotDef,
        "new_sym": robot_def.new_sym,
        "model_name": "psm",
    }
    exec(compile(src, "main_psm.ipynb[cell %d]" % index, "exec"), ns)
    return index, src, ns


def frame_names(ns):
    """The cell's own names of its frames (`L_1 = 1`, ..., `F_67 = 16`): number -> name."""
    rd = ns["robot_def"]
    names = {}
    for k, v in ns.items():
        if isinstance(v, int) and not isinstance(v, bool) and (k.startswith(("L_", "M_", "F_"))):
            assert v not in names, "two names for frame %d" % v
            names[v] = k
    assert sorted(names) == list(rd.link_nums), "frame names do not cover the frames"
    return {str(k): names[k] for k in sorted(names)}


def build(pkg):
    import numpy as np
    import sympy

    robot_def, geometry, dynamics_mod = load_package(pkg)
    index, src, ns = run_cell(pkg, robot_def)
    rd = ns["robot_def"]
    geom = geometry.Geometry(rd)
    recorded = {}
    find = dynamics_mod.find_dyn_parm_deps

    def spy(*a):
        # Records the package's own result; the returned value is passed on unchanged.
        recorded["r"], recorded["P_X"], recorded["P"] = out = find(*a)
        return out

    dynamics_mod.find_dyn_parm_deps = spy
    np.random.seed(SEED)
    dyn = dynamics_mod.Dynamics(rd, geom)
    return {
        "cell_index": index,
        "cell_sha256": hashlib.sha256(src.encode()).hexdigest(),
        "H": dyn.H,
        "frame_names": frame_names(ns),
        "coordinates": [str(s) for s in rd.coordinates],
        "vars": list(rd.coordinates) + list(rd.d_coordinates) + list(rd.dd_coordinates),
        "bary_params": [str(s) for s in rd.bary_params],
        "base_num": int(dyn.base_num),
        "base_columns": [int(k) for k in recorded["P"][: dyn.base_num]],
        "base_params": [str(dyn.base_param[i, 0]) for i in range(dyn.base_num)],
    }


def states():
    import numpy as np

    rng = np.random.default_rng(SEED)
    out = []
    for s in range(N_STATES):
        q = rng.uniform(LOWER, UPPER)
        qd = rng.uniform(-np.array(QD_MAX), QD_MAX)
        qdd = rng.uniform(-np.array(QDD_MAX), QDD_MAX)
        if s in ZERO_QD_STATES:
            qd[:] = 0.0
        if s == EQUAL_Q67_STATE:
            qd[6] = qd[5]
        out.append((q.tolist(), qd.tolist(), qdd.tolist()))
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("package")
    ap.add_argument("out")
    ap.add_argument("--cache")
    a = ap.parse_args()
    pkg = os.path.abspath(a.package)
    sys.setrecursionlimit(100000)

    import mpmath
    import numpy as np
    import sympy

    if a.cache and os.path.exists(a.cache):
        model = pickle.load(open(a.cache, "rb"))
    else:
        model = build(pkg)
        if a.cache:
            with open(a.cache, "wb") as f:
                pickle.dump(model, f)

    if "frame_names" not in model:
        robot_def = sys.modules.get("robot_def") or load_package(pkg)[0]
        model["frame_names"] = frame_names(run_cell(pkg, robot_def)[2])
    H = model["H"]
    n, p = H.shape
    mpmath.mp.dps = 40
    f_mp = sympy.lambdify(model["vars"], H, modules="mpmath")
    f_np = sympy.lambdify(model["vars"], H, modules="numpy")
    entries = []
    max_np = 0.0
    for q, qd, qdd in states():
        args = q + qd + qdd
        y = np.array(f_mp(*[mpmath.mpf(x) for x in args]).tolist(), dtype=float)
        y_np = np.array(f_np(*args), dtype=float)
        max_np = max(max_np, float(np.abs(y - y_np).max()))
        assert y.shape == (n, p)
        entries.append({"q": q, "qd": qd, "qdd": qdd, "regressor": y.tolist()})

    try:
        commit = subprocess.check_output(["git", "-C", pkg, "rev-parse", "HEAD"], text=True).strip()
    except Exception:
        commit = os.environ.get("WANG_COMMIT", "unknown")
    out = {
        "provenance": {
            "package": "WPI-AIM/dvrk_dynamics_identification (GitHub)",
            "package_commit": commit,
            "model": "main_psm.ipynb cell %d (model_name = 'psm'), sha256 of its source %s"
            % (model["cell_index"], model["cell_sha256"]),
            "built_by": "robot_def.RobotDef, kinematics/geometry.Geometry, dynamics/dynamics.Dynamics (the package's)",
            "script": SCRIPT,
            "date": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d"),
            "python": platform.python_version(),
            "sympy": sympy.__version__,
            "numpy": np.__version__,
            "evaluation": "lambdify(H, 'mpmath') at 40 digits, rounded to f64; numpy lambdify differs by at most %.3e"
            % max_np,
            "states": "numpy default_rng(%d): q uniform in the psm-dynamics.toml limits, |qd_i| <= %s, |qdd_i| <= %s; states %s have qd = 0 exactly, state %d has qd6 = qd7"
            % (SEED, QD_MAX, QDD_MAX, list(ZERO_QD_STATES), EQUAL_Q67_STATE),
        },
        "frame_names": model["frame_names"],
        "coordinates": model["coordinates"],
        "parameter_names": model["bary_params"],
        "base_num": model["base_num"],
        "base_columns": model["base_columns"],
        "base_parameters": model["base_params"],
        "states": entries,
    }
    with open(a.out, "w") as f:
        json.dump(out, f, indent=1)
        f.write("\n")
    print("wrote %s: %d states, %d x %d, numpy vs mpmath %.3e" % (a.out, len(entries), n, p, max_np))


if __name__ == "__main__":
    main()
