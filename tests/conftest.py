import numpy as np
import pytest
from scipy.integrate import solve_ivp

import rotchain
from rotchain.robot.trajectory import Trajectory


@pytest.fixture(scope="session")
def chain():
    return rotchain.Chain()


def scipy_top(Lbar, Tbar, c, sigma=1.0, rtol=1e-12, atol=1e-14):
    """Independent reference: (r/L, h/L) from scipy's DOP853 on the same shape equation."""

    def f(s, y):
        a = Tbar + sigma * s
        q = np.hypot(a, y[0])
        return [y[1], -y[0] / q, a / q]

    sol = solve_ivp(f, (0.0, Lbar), [c / np.sqrt(1 - c * c) * Tbar, 0.0, 0.0], method="DOP853", rtol=rtol, atol=atol)
    assert sol.success
    return -sol.y[1, -1] / Lbar, sol.y[2, -1] / Lbar


def random_cube(n, seed, Lbar=(0.5, 40.0), Tbar=(0.01, 21.0), c=(0.01, 0.999)):
    """Random points of the paper's cube, log-uniform in Tbar (its scale matters, not its size)."""
    rng = np.random.default_rng(seed)
    return (
        rng.uniform(*Lbar, n),
        np.exp(rng.uniform(np.log(Tbar[0]), np.log(Tbar[1]), n)),
        rng.uniform(*c, n),
    )


@pytest.fixture(scope="session")
def paper_atlas(chain):
    """The paper's cube at half its resolution (25^3, 10 links): about 6 s to sweep."""
    model = rotchain.LumpedModel(chain, links=10)
    grid = np.linspace(1, 40, 25), np.linspace(0.42, 21, 25), np.linspace(0.01, 0.999, 25)
    return rotchain.sweep(model, *grid, progress=False)


@pytest.fixture(scope="session")
def first_mode_plan(paper_atlas):
    """rest -> the first mode (lobes = 1), for the paper's robot."""
    from rotchain.planning.planner import plan
    from rotchain.planning.targets import Mode

    return plan(paper_atlas, "rest", Mode(lobes=1), rotchain.Manipulator.paper())


def steady_run(model, configuration, seconds):
    """The controls turning ``model``'s chain steadily at ``configuration`` for
    ``seconds``, sampled every 10 ms."""
    s = model.chain.configuration(*configuration)
    t = np.linspace(0.0, seconds, int(round(100 * seconds)) + 1)
    return Trajectory(t, np.full_like(t, s.r), np.full_like(t, s.omega), np.full_like(t, s.h))
