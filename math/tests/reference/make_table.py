"""Reference values of sin and cos for math/tests/accuracy.rs, from mpmath (MPFR-style
arbitrary precision, 1200 bits so that arguments up to 1.8e308 are reduced exactly).

Each line: x, sin x as hi + lo, cos x as hi + lo (f64 bit patterns in hex; hi is the correctly
rounded value, lo the next 53 bits). Run: python3 make_table.py > sincos_table.txt
"""
import random
import struct

import mpmath
from mpmath import mp, mpf

mp.prec = 1200
random.seed(20261216)


def bits(x):
    return struct.unpack("<Q", struct.pack("<d", x))[0]


def from_bits(b):
    return struct.unpack("<d", struct.pack("<Q", b))[0]


def hi_lo(v):
    hi = float(v)  # mpmath rounds to nearest
    lo = float(v - mpf(hi))
    return hi, lo


cases = set()
half_pi = mp.pi / 2
# Nearest doubles to k * pi/2 and their neighbours: the cancellation cases of the reduction.
for k in list(range(1, 400)) + [random.randrange(400, 1 << 21) for _ in range(300)]:
    c = float(k * half_pi)
    s = 1 if k % 2 else -1
    for d in (-1, 0, 1):
        cases.add(s * from_bits(bits(c) + d))
# x = h * 2^e for the continued-fraction convergents h/k of pi/2: for e >= 0 the doubles
# closest to a multiple (k * 2^e) of pi/2, the hardest reductions.
cf = []
v = half_pi
for _ in range(40):
    a = int(mpmath.floor(v))
    cf.append(a)
    v = 1 / (v - a)
h0, h1, k0, k1 = 0, 1, 1, 0
for a in cf:
    h0, h1 = h1, a * h1 + h0
    k0, k1 = k1, a * k1 + k0
    for e in range(-60, 60, 3):
        x = mpf(h1) * mpf(2) ** e
        if 1e-300 < x < 1e300 and h1 < 2**53:
            cases.add(float(x))
# Around pi/4 and 3pi/4 (the kernel's domain edge and the quadrant switch).
for m in (mp.pi / 4, 3 * mp.pi / 4, mp.pi, 2 * mp.pi):
    c = float(m)
    for d in range(-20, 21):
        cases.add(from_bits(bits(c) + d))
# Small, tiny and subnormal arguments.
for _ in range(200):
    cases.add(random.uniform(-1, 1) * 2.0 ** random.randrange(-1074, 0))
for b in (1, 2, 3, 0x000F_FFFF_FFFF_FFFF, 0x0010_0000_0000_0000):
    cases.add(from_bits(b))
# Medium: uniform on [-2^21, 2^21] and log-uniform magnitudes.
for _ in range(400):
    cases.add(random.uniform(-(2.0**21), 2.0**21))
for _ in range(400):
    cases.add(random.choice((1, -1)) * 2.0 ** random.uniform(-30, 21))
# Huge: log-uniform up to the largest double, the classic worst case of argument reduction
# (6381956970095103 * 2^797), and the largest double.
for _ in range(400):
    cases.add(random.choice((1, -1)) * 10.0 ** random.uniform(6, 308))
cases.add(6381956970095103.0 * 2.0**797)
cases.add(from_bits(0x7FEF_FFFF_FFFF_FFFF))
cases.add(-from_bits(0x7FEF_FFFF_FFFF_FFFF))
cases.discard(0.0)

for x in sorted(cases, key=lambda x: (abs(x), x)):
    s = hi_lo(mpmath.sin(mpf(x)))
    c = hi_lo(mpmath.cos(mpf(x)))
    print(" ".join(f"{bits(v):016x}" for v in (x, *s, *c)))
