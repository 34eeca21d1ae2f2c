#!/usr/bin/env python3
"""Dense goal evaluation in numpy: the baseline a Python robotics user would write.

Reads the problems that `lingo-tests`' `argmax-problems` binary writes (JSON), evaluates the
same log-density densely on the same grid with vectorised numpy (float64, the numpy default),
takes the first maximum in the same row-major order, and prints one JSON object per problem
with the median time and the cell it found. Used by scripts/bench-argmax.sh.
"""
import json
import math
import sys
import time

import numpy as np

LN_2PI = math.log(2.0 * math.pi)


def log_i0(k):
    """log I0(k), stable for k up to 1e9 (np.i0 overflows past ~700)."""
    if k < 700.0:
        return math.log(float(np.i0(k)))
    s, t, n = 1.0, 1.0, 1
    while n < 30:
        nt = t * (2 * n - 1) ** 2 / (8.0 * n * k)
        if nt >= t:
            break
        t = nt
        s += t
        n += 1
    return k - 0.5 * math.log(2 * math.pi * k) + math.log(s)


def evaluate(problem, xs, ys):
    X, Y = np.meshgrid(xs, ys)  # shape (ny, nx): row iy, column ix, row-major as lingo-core
    total = np.zeros_like(X)
    for step in problem["steps"]:
        logs = []
        for c in step:
            dx = X - c["center"][0]
            dy = Y - c["center"][1]
            r = np.hypot(dx, dy)
            phi = np.arctan2(dy, dx)
            z = (r - c["mu_d"]) / c["sigma_d"]
            k = c["kappa"]
            logs.append(
                c["log_weight"] - 0.5 * z * z - math.log(c["sigma_d"]) - 0.5 * LN_2PI
                + k * np.cos(phi - c["mu_phi"]) - LN_2PI - log_i0(k)
            )
        logs = np.stack(logs)
        m = logs.max(axis=0)
        total += m + np.log(np.exp(logs - m).sum(axis=0))
    return total


def main():
    data = json.load(open(sys.argv[1]))
    repeats = int(sys.argv[2]) if len(sys.argv) > 2 else 10
    g = data["grid"]
    nx, ny = g["nx"], g["ny"]
    dx = (g["max"][0] - g["min"][0]) / nx
    dy = (g["max"][1] - g["min"][1]) / ny
    xs = g["min"][0] + (np.arange(nx) + 0.5) * dx
    ys = g["min"][1] + (np.arange(ny) + 0.5) * dy
    for p in data["problems"]:
        times = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            total = evaluate(p, xs, ys)
            idx = int(np.argmax(total))  # first maximum in row-major order
            times.append(time.perf_counter() - t0)
        iy, ix = divmod(idx, nx)
        print(json.dumps({"name": p["name"], "median_s": float(np.median(times)), "cell": [ix, iy]}))


if __name__ == "__main__":
    main()
