"""The paper's stability sweep (50 x 50 x 50, 10 links) against a numpy/scipy pipeline.

    python benches/python/sweep_vs_numpy.py [--sample 300] [--grid 50]

rotchain sweeps the whole grid, on 2 threads and on 1. A straightforward numpy/scipy
pipeline does the same work on a random sample of the grid points: the shape by
``solve_ivp`` (DOP853, same tolerance), the lumped equilibrium by the recursion, the
Jacobian in numpy (written here from docs/model.md, independently of the Rust code) and
``numpy.linalg.eigvals``. Its time per configuration is scaled to the grid, and
``numpy.linalg.eigvals`` alone is timed on the same matrices. The pipeline's
``lambda_max`` is compared with rotchain's at the sampled points.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from scipy.integrate import solve_ivp

import rotchain

K_PAPER = 8.49079e6
AIR = rotchain.Air()


def shape(Lbar, Tbar, c):
    def f(s, y):
        a = Tbar + s
        q = np.hypot(a, y[0])
        return [y[1], -y[0] / q, a / q]

    sol = solve_ivp(f, (0.0, Lbar), [c / np.sqrt(1 - c * c) * Tbar, 0.0, 0.0], method="DOP853", rtol=1e-10, atol=1e-12)
    rho, drho = -sol.y[1, 1:], sol.y[0, 1:]
    return -sol.y[1, -1], sol.y[2, -1], np.count_nonzero(np.diff(np.sign(rho)) != 0), np.count_nonzero(np.diff(np.sign(drho[:-1])) != 0)


def equilibrium(chain, Lbar, Tbar, c, n):
    omega = np.sqrt(Lbar * chain.g / chain.length)
    m, l0 = chain.density * chain.length / n, chain.length / n
    T = Tbar * chain.density * chain.g**2 / omega**2
    F = np.array([T * c / np.sqrt(1 - c * c), 0.0, T + 0.5 * m * chain.g])
    x = np.zeros((n + 1, 3))
    tension = np.zeros(n)
    for i in range(1, n + 1):
        tension[i - 1] = np.linalg.norm(F)
        x[i] = x[i - 1] + F / tension[i - 1] * (l0 + tension[i - 1] / K_PAPER)
        F = F + np.array([-m * omega**2 * x[i, 0], -m * omega**2 * x[i, 1], m * chain.g])
    return omega, m, x, tension


def air_force(l, v, diameter):
    """Drag and lift on a link (docs/model.md section 3)."""
    L, V = np.linalg.norm(l), np.linalg.norm(v)
    sin = np.linalg.norm(np.cross(l, v)) / (L * V)
    cos = -np.dot(l, v) / (L * V)
    q = 0.5 * AIR.density * diameter * L * V**2
    w = np.cross(np.cross(v, l), v)
    return q * (AIR.c_f + AIR.c_n * sin**3) * (-v / V) + q * AIR.c_n * sin**2 * cos * (-w / np.linalg.norm(w))


def jacobian(chain, omega, m, x, tension, n):
    """The Jacobian in numpy: springs and rotation in closed form, the air force by central
    differences (as a straightforward implementation would)."""
    dim = 3 * (n - 1)
    J = np.zeros((2 * dim, 2 * dim))
    J[:dim, dim:] = np.eye(dim)
    W = np.array([[0.0, -omega, 0.0], [omega, 0.0, 0.0], [0.0, 0.0, 0.0]])

    def spring(l, t):
        L = np.linalg.norm(l)
        e = l / L
        return t / L * (np.eye(3) - np.outer(e, e)) + K_PAPER * np.outer(e, e)

    for i in range(1, n):
        r = dim + 3 * (i - 1)
        Sb, Sa = spring(x[i] - x[i - 1], tension[i - 1]), spring(x[i + 1] - x[i], tension[i])
        block = -Sb - Sa + m * omega**2 * np.diag([1.0, 1.0, 0.0])
        l, v = x[i] - x[i - 1], W @ x[i]
        dl, dv = np.zeros((3, 3)), np.zeros((3, 3))
        for k in range(3):
            e = np.zeros(3)
            e[k] = 1e-7
            dl[:, k] = (air_force(l + e, v, chain.diameter) - air_force(l - e, v, chain.diameter)) / 2e-7
            dv[:, k] = (air_force(l, v + e, chain.diameter) - air_force(l, v - e, chain.diameter)) / 2e-7
        J[r : r + 3, 3 * (i - 1) : 3 * i] = (block + dl + dv @ W) / m
        if i > 1:
            J[r : r + 3, 3 * (i - 2) : 3 * (i - 1)] = (Sb - dl) / m
        if i + 1 < n:
            J[r : r + 3, 3 * i : 3 * (i + 1)] = Sa / m
        J[r : r + 3, dim + 3 * (i - 1) : dim + 3 * i] = (-2.0 * m * W + dv) / m
    return J


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--grid", type=int, default=50)
    ap.add_argument("--sample", type=int, default=300)
    ap.add_argument("--links", type=int, default=10)
    args = ap.parse_args()
    chain = rotchain.Chain()
    model = rotchain.LumpedModel(chain, links=args.links)
    axes = np.linspace(1.0, 40.0, args.grid), np.linspace(0.0, 21.0, args.grid + 1)[1:], np.linspace(0.01, 0.999, args.grid)
    n_grid = args.grid**3

    t0 = time.perf_counter()
    atlas = rotchain.sweep(model, *axes, threads=2, progress=False)
    t2 = time.perf_counter() - t0
    t0 = time.perf_counter()
    rotchain.sweep(model, *axes, threads=1, progress=False)
    t1 = time.perf_counter() - t0

    rng = np.random.default_rng(0)
    idx = [tuple(int(rng.integers(s)) for s in atlas.shape) for _ in range(args.sample)]
    matrices, lam = [], []
    t0 = time.perf_counter()
    for i, j, k in idx:
        L, T, c = axes[0][i], axes[1][j], axes[2][k]
        shape(L, T, c)
        omega, m, x, tension = equilibrium(chain, L, T, c, args.links)
        J = jacobian(chain, omega, m, x, tension, args.links)
        lam.append(np.linalg.eigvals(J).real.max())
        matrices.append(J)
    t_numpy = (time.perf_counter() - t0) / args.sample
    t0 = time.perf_counter()
    for J in matrices:
        np.linalg.eigvals(J)
    t_eig = (time.perf_counter() - t0) / args.sample
    ours = np.array([atlas.lambda_max[ix] for ix in idx])
    verdicts = np.mean((np.array(lam) <= rotchain.atlas.STABILITY_TOLERANCE) == (ours <= rotchain.atlas.STABILITY_TOLERANCE))

    print(f"grid {args.grid}^3 = {n_grid} configurations, {args.links} links, air")
    print(f"rotchain sweep, 2 threads: {t2:7.2f} s ({t2 / n_grid * 1e6:.0f} us per configuration)")
    print(f"rotchain sweep, 1 thread : {t1:7.2f} s ({t1 / n_grid * 1e6:.0f} us per configuration); 2 threads {t1 / t2:.2f}x faster")
    print(f"numpy/scipy pipeline     : {t_numpy * n_grid:7.2f} s scaled from {args.sample} points ({t_numpy * 1e6:.0f} us each)")
    print(f"numpy.linalg.eigvals alone: {t_eig * 1e6:.0f} us per matrix")
    print(f"whole sweep vs numpy pipeline (2 threads): {t_numpy * n_grid / t2:.0f}x faster")
    print(f"rotchain per configuration / eigvals alone: {t1 / n_grid / t_eig:.2f} (1 thread), {t2 / n_grid / t_eig:.2f} (2 threads)")
    print(f"lambda_max, numpy pipeline vs rotchain: same verdict at {verdicts:.1%} of the sample, "
          f"median |difference| {np.median(np.abs(np.array(lam) - ours)):.1e} 1/s")


if __name__ == "__main__":
    main()
