"""Writes scipy_sosfiltfilt.json: scipy's Butterworth design and zero-phase filtering of a test
signal, the reference of poekin's filter (tests/identify.rs). Run with scipy and numpy:
    python3 make_scipy_sosfiltfilt.py > scipy_sosfiltfilt.json
"""
import json

import numpy as np
import scipy
from scipy import signal

fs = 200.0
k = np.arange(500)
t = k / fs
# Smooth motion, a friction-like square wave, a component above the cutoff and a ramp.
x = (np.sin(2 * np.pi * 1.3 * t) + 0.5 * np.sign(np.sin(2 * np.pi * 0.7 * t + 0.3))
     + 0.2 * np.sin(2 * np.pi * 17.0 * t) + 0.01 * k + 0.3)
cases = []
for order, fc in [(6, 5.0), (3, 20.0)]:
    sos = signal.butter(order, fc, btype="low", fs=fs, output="sos")
    # poekin pads by three time constants of the cutoff, at least scipy's default 3 (order + 1).
    padlen = max(int(np.ceil(3 * fs / fc)), 3 * (order + 1))
    y = signal.sosfiltfilt(sos, x, padtype="odd", padlen=padlen)
    cases.append({"order": order, "cutoff": fc, "padlen": padlen,
                  "sos": sos.tolist(), "y": y.tolist()})
print(json.dumps({"generator": f"scipy {scipy.__version__}, numpy {np.__version__}",
                  "rate": fs, "x": x.tolist(), "cases": cases}))
