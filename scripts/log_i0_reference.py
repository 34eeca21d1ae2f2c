#!/usr/bin/env python3
"""Writes core/tests/data/log_i0.txt: log I0(kappa) at 50 significant digits (mpmath).

The table is the high-precision reference for lingo-core's log_i0; it is committed so that the
test needs no Python. Regenerate with:
    pip install --target .pydeps mpmath && PYTHONPATH=.pydeps python3 scripts/log_i0_reference.py
"""
import mpmath

mpmath.mp.dps = 50
kappas = set()
# Dense near zero, where log I0 ~ kappa^2 / 4 and relative precision is hardest.
for e in range(-12, 0):
    for m in (1, 2, 5):
        kappas.add(mpmath.mpf(m) * mpmath.mpf(10) ** e)
# Every regime boundary, in fine steps from 0 to 100.
for i in range(1, 2001):
    kappas.add(mpmath.mpf(i) / 20)
# Large kappa, log-spaced up to 1e9.
for i in range(0, 141):
    kappas.add(mpmath.mpf(10) ** (2 + mpmath.mpf(i) / 20))
with open("core/tests/data/log_i0.txt", "w") as f:
    f.write("# kappa log_i0(kappa), mpmath at 50 digits; see scripts/log_i0_reference.py\n")
    for k in sorted(kappas):
        f.write(f"{mpmath.nstr(k, 20)} {mpmath.nstr(mpmath.log(mpmath.besseli(0, k)), 25)}\n")
