"""The forward map against an independent solution, its invariants, and its array interface."""

import numpy as np
import pytest
from conftest import random_cube, scipy_top

import rotchain


def test_agrees_with_scipy_dop853_over_the_cube(chain):
    L, T, c = random_cube(200, seed=1)
    out = chain.forward(L, T, c)
    ref = np.array([scipy_top(*p) for p in zip(L, T, c)])
    r, h = out["r"] / chain.length, out["h"] / chain.length
    # 1e-8 relative where the top end is off the axis (|r| >= 1e-3 L); below, where r/L
    # passes through zero, relative error is meaningless and the bound is 1e-11 absolute.
    assert np.all(np.abs(r - ref[:, 0]) <= 1e-8 * np.maximum(np.abs(ref[:, 0]), 1e-3))
    assert np.all(np.abs(h - ref[:, 1]) <= 1e-8 * np.abs(ref[:, 1]))


def test_reversed_gravity_agrees_with_scipy():
    top = rotchain.Chain(fixed_end="top")
    L, T, c = random_cube(30, seed=2, Lbar=(0.5, 10.0))
    T = L + T  # the top-fixed chain needs Tbar > Lbar
    out = top.forward(L, T, c)
    ref = np.array([scipy_top(*p, sigma=-1.0) for p in zip(L, T, c)])
    assert np.allclose(out["r"] / top.length, ref[:, 0], rtol=1e-8, atol=1e-11)
    assert np.allclose(out["h"] / top.length, ref[:, 1], rtol=1e-8, atol=0)


def test_configuration_is_consistent(chain):
    q = chain.configuration(17.0, 0.3, 0.4, n_points=4001)
    assert q.s[0] == 0 and q.s[-1] == pytest.approx(chain.length, rel=1e-14)
    assert q.rho[0] == 0 and q.z[0] == 0
    assert q.rho[-1] == pytest.approx(q.r, rel=1e-12) and q.z[-1] == pytest.approx(q.h, rel=1e-12)
    # Inextensible: the sampled curve is L long.
    assert np.hypot(np.diff(q.rho), np.diff(q.z)).sum() == pytest.approx(chain.length, rel=1e-6)
    # Tension: F z' = mu g s + T along the chain.
    # (central differences inside, the exact slope z'(0) = sqrt(1 - c^2) at the fixed end).
    dz = np.gradient(q.z, q.s)[1:-1]
    assert np.allclose(q.tension[1:-1] * dz, chain.density * chain.g * q.s[1:-1] + q.T, rtol=1e-5)
    assert q.tension[0] == pytest.approx(q.T / np.sqrt(1 - 0.4**2), rel=1e-14)
    assert q.max_tension >= q.tension.max() - 1e-12
    assert q.omega == pytest.approx(np.sqrt(17.0 * chain.g / chain.length))
    assert q.T == pytest.approx(0.3 * chain.density * chain.g**2 / q.omega**2)


def test_modes_count_axis_crossings_and_half_waves(chain):
    q = chain.configuration(24.15, 1.0, 0.6, n_points=2001)
    rho = q.rho[1:]
    assert q.crossings == np.count_nonzero(np.diff(np.sign(rho)) != 0)
    assert q.lobes == np.count_nonzero(np.diff(np.sign(np.diff(q.rho))) != 0)
    assert (q.crossings, q.lobes) == (2, 3)


def test_forward_broadcasts_and_matches_configuration(chain):
    Lbar = np.array([2.0, 10.0, 30.0])
    out = chain.forward(Lbar[:, None], [[0.5, 4.0]], 0.3)
    assert out["r"].shape == (3, 2)
    assert out["crossings"].dtype.kind == "i"
    q = chain.configuration(10.0, 4.0, 0.3)
    assert out["r"][1, 1] == q.r and out["h"][1, 1] == q.h and out["max_tension"][1, 1] == q.max_tension
    assert set(out) == {"r", "omega", "h", "T", "crossings", "lobes", "max_tension"}
    empty = chain.forward([], [], [])
    assert empty["r"].shape == (0,)


def test_results_do_not_depend_on_threads(chain):
    L, T, c = random_cube(500, seed=3)
    one = chain.forward(L, T, c, threads=1)
    two = chain.forward(L, T, c, threads=2)
    for k in one:
        assert np.array_equal(one[k], two[k])


def test_tolerance_controls_the_error(chain):
    ref = scipy_top(20.0, 0.5, 0.5)[0] * chain.length
    errors = [abs(chain.forward(20.0, 0.5, 0.5, rtol=rtol, atol=rtol * 1e-2)["r"] - ref) for rtol in (1e-6, 1e-8, 1e-10)]
    assert errors[0] > errors[1] > errors[2]
    assert errors[2] < 1e-11


def test_vectorised_forward_releases_the_gil(chain):
    """Python code in another thread keeps running while Rust computes."""
    import threading
    import time

    L, T, c = random_cube(100_000, seed=6)
    span = {}

    def work():
        span["start"] = time.perf_counter()
        chain.forward(L, T, c, threads=1)
        span["end"] = time.perf_counter()

    worker = threading.Thread(target=work)
    ticks = []
    worker.start()
    while worker.is_alive():
        ticks.append(time.perf_counter())
    worker.join()
    inside = [t for t in ticks if span["start"] + 0.05 < t < span["end"] - 0.05]
    assert span["end"] - span["start"] > 0.2
    assert len(inside) > 1000


def test_the_slack_is_the_length_beyond_the_tops_reach():
    chain = rotchain.Chain()
    # A top at the chain's full length from the fixed end, straight up or along a 3-4-5
    # triangle, leaves no slack; one 2 cm nearer leaves 2 cm.
    assert np.allclose(chain.slack([0.0, 0.3, 0.0], [0.5, 0.4, 0.48]), [0.0, 0.0, 0.02], atol=1e-15)
