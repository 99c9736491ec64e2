"""Vectorised forward map against scipy's solve_ivp, one configuration at a time.

    python benches/python/forward_vs_scipy.py [--n 100000] [--scipy-sample 2000] [--threads 2]

rotchain evaluates all ``--n`` random configurations of the paper's cube in one call.
scipy's DOP853 at the same tolerance (rtol 1e-10, atol 1e-12) solves the same problems one
by one; it takes about a millisecond each, so it runs on the first ``--scipy-sample`` of
them and its per-configuration time is scaled to ``--n`` (stated in the output). Both
results are checked against each other, so the ratio compares equal work.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from scipy.integrate import solve_ivp

import rotchain


def scipy_forward(Lbar, Tbar, c, rtol, atol):
    def f(s, y):
        a = Tbar + s
        q = np.hypot(a, y[0])
        return [y[1], -y[0] / q, a / q]

    sol = solve_ivp(f, (0.0, Lbar), [c / np.sqrt(1 - c * c) * Tbar, 0.0, 0.0], method="DOP853", rtol=rtol, atol=atol)
    return -sol.y[1, -1], sol.y[2, -1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n", type=int, default=100_000)
    ap.add_argument("--scipy-sample", type=int, default=2000)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    rtol, atol = 1e-10, 1e-12

    rng = np.random.default_rng(args.seed)
    Lbar = rng.uniform(0.5, 40.0, args.n)
    Tbar = np.exp(rng.uniform(np.log(0.01), np.log(21.0), args.n))
    c = rng.uniform(0.01, 0.999, args.n)
    chain = rotchain.Chain()

    chain.forward(Lbar[:100], Tbar[:100], c[:100], rtol=rtol, atol=atol, threads=args.threads)  # warm-up
    t0 = time.perf_counter()
    out = chain.forward(Lbar, Tbar, c, rtol=rtol, atol=atol, threads=args.threads)
    t_rot = time.perf_counter() - t0
    t0 = time.perf_counter()
    chain.forward(Lbar, Tbar, c, rtol=rtol, atol=atol, threads=1)
    t_rot1 = time.perf_counter() - t0

    m = min(args.scipy_sample, args.n)
    t0 = time.perf_counter()
    ref = np.array([scipy_forward(Lbar[i], Tbar[i], c[i], rtol, atol) for i in range(m)])
    t_sci = (time.perf_counter() - t0) / m * args.n

    scale = chain.length / Lbar[:m]
    dr = np.abs(out["r"][:m] - ref[:, 0] * scale).max()
    dh = np.abs(out["h"][:m] - ref[:, 1] * scale).max()
    print(f"configurations: {args.n} (paper's cube; rtol {rtol:g}, atol {atol:g})")
    print(f"rotchain, {args.threads} threads: {t_rot:8.3f} s  ({t_rot / args.n * 1e6:.2f} us per configuration)")
    print(f"rotchain, 1 thread : {t_rot1:8.3f} s  (threads speed-up {t_rot1 / t_rot:.2f}x)")
    print(f"scipy DOP853 loop  : {t_sci:8.3f} s  (measured on {m}, scaled to {args.n})")
    print(f"largest difference on the sample: r {dr:.1e} m, h {dh:.1e} m")
    print(f"ratio scipy / rotchain ({args.threads} threads): {t_sci / t_rot:.0f}x")


if __name__ == "__main__":
    main()
