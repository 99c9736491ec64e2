"""The way from the first rotation mode into the second, for the paper's chain and robot.
At ``Tbar = 0.42`` an unstable band parts the stable regions of the two modes (at ``Lbar``
8 and 13), with ``lambda_max`` near 1.7 1/s however many links resolve it. Only shapes
within tens of microns of the axis pass it with ``lambda_max <= 1``: there the chain's
elastic stretch outweighs its sag. In simulation, crossing the band leaves the chain
oscillating by a centimetre, and the robot cannot keep it near the axis to pass below it."""

import numpy as np
import pytest

import rotchain
from rotchain.chain import PAPER_STIFFNESS
from rotchain.planner import quasi_static_trajectory


def model(chain, links, fixed_axial=True):
    """The paper's 10-link model with ``links`` links: the same chain (``with_links`` holds
    its axial stiffness ``k l0``), or with the paper's link stiffness kept per link, the
    chain softening as links are added."""
    if fixed_axial:
        return rotchain.LumpedModel(chain, links=10).with_links(links)
    return rotchain.LumpedModel(chain, links=links, stiffness=PAPER_STIFFNESS)


def widest_passage(m, Lbar=10.0, Tbar=0.42):
    """The largest ``c`` up to which ``lambda_max <= 1`` at ``(Lbar, Tbar)``, by bisection in
    ``log c`` (``lambda_max`` rises with ``c`` there)."""
    lo, hi = 1e-4, 0.1
    for _ in range(20):
        mid = np.sqrt(lo * hi)
        lo, hi = (mid, hi) if m.lambda_max(Lbar, Tbar, mid) <= 1.0 else (lo, mid)
    return lo


@pytest.mark.parametrize("links", [40, 160])
def test_an_unstable_band_parts_the_modes(chain, links):
    m = model(chain, links)
    assert chain.configuration(8.0, 0.42, 0.1).lobes == 1 and chain.configuration(13.0, 0.42, 0.1).lobes == 2
    assert m.lambda_max(8.0, 0.42, 0.1) <= 0 and m.lambda_max(13.0, 0.42, 0.1) <= 0
    band = [m.lambda_max(L, 0.42, c) for L in (9.5, 10.0, 10.5) for c in (0.02, 0.1, 0.3)]
    assert min(band) > 1.5                            # 1/s; measured 1.65 to 1.78 at 40 links, 1.62 to 1.73 at 160


def test_only_shapes_within_microns_of_the_axis_pass_the_band(chain):
    held = [widest_passage(model(chain, n)) for n in (10, 40, 160)]
    assert np.ptp(held) < 0.1 * held[0]              # converged: 0.00190 to 0.00199
    q = chain.configuration(10.0, 0.42, held[-1])
    assert np.abs(q.rho).max() < 50e-6                 # m from the axis; measured 43 um
    assert chain.length - q.h < 50e-9                  # m of sag; measured 33 nm
    # With the link stiffness kept per link, the chain stretches more with every link added,
    # and the passage widens as the square root of the links: a convergence study must hold
    # the axial stiffness.
    softening = [widest_passage(model(chain, n, fixed_axial=False)) for n in (10, 40, 160)]
    assert softening[1] / softening[0] == pytest.approx(2.0, rel=0.1)
    assert softening[2] / softening[1] == pytest.approx(2.0, rel=0.1)


def test_crossing_the_band_leaves_the_chain_off_the_second_mode(chain):
    """The leg from the first mode straight across the band to a stable second-mode
    configuration arrives on its branch, but passes lambda_max 2.2 1/s; executed in the
    4.1 s that keep it quasi-static, the chain reaches the goal oscillating by a centimetre
    (the 2.7 s the robot allows at most give the same)."""
    m = rotchain.LumpedModel(chain, links=10)
    a, b = (8.0, 0.42, 0.2), (13.0, 0.42, 0.32)
    q = chain.configuration(*b)
    branch = rotchain.follow(chain, a, [(q.r, q.omega, q.h)], model=m)
    assert branch.outcome == "reached" and np.allclose(branch.end, b, rtol=1e-6)
    assert 2.0 < branch.lambda_max.max() < 2.5          # 1/s; measured 2.22
    trajectory = quasi_static_trajectory(m, rotchain.Manipulator.paper(), [a, b], hold=[0.0, 5.0])
    sim = rotchain.simulate(m, a, trajectory, output_dt=0.05)
    hold = sim.t >= trajectory["waypoint_times"][-1]
    assert sim.distance[hold].max() > 5e-3              # m; measured 14 mm
    assert set(sim.lobes[hold]) != {2}                  # measured 1 to 5 lobes


def test_the_near_straight_passage_fails_in_simulation(chain):
    """Closing the first mode's bow to 27 um from the axis, spinning up through the band
    and opening into the second mode keeps lambda_max below 0.5 1/s on the branch (with
    legs that break the paper's dc > 0.1). The robot cannot execute it: the first legs leave the chain
    oscillating by millimetres, a hundred times the planned shapes near the axis."""
    m = rotchain.LumpedModel(chain, links=10)
    way = [(8.0, 0.42, c) for c in (0.2, 0.1, 0.05, 0.02, 0.008, 0.003, 0.001)] + [(10.5, 0.42, 0.001), (12.75, 0.42, 0.001), (13.0, 0.42, 0.05), (13.0, 0.42, 0.2)]
    trajectory = quasi_static_trajectory(m, rotchain.Manipulator.paper(), way, hold=[0.0] * (len(way) - 1) + [5.0])
    assert np.nanmax(trajectory["lambda_max"]) < 0.5     # 1/s; measured 0.46
    assert chain.configuration(*way[0]).lobes == 1 and chain.configuration(*way[-1]).lobes == 2
    sim = rotchain.simulate(m, way[0], trajectory, output_dt=0.05)
    first = sim.t <= trajectory["waypoint_times"][1]
    assert sim.distance[first].max() > 1e-3             # m; measured 2.1 mm
    hold = sim.t >= trajectory["waypoint_times"][-1]
    assert sim.distance[hold].max() > 5e-3              # m; measured 8.7 mm
    assert set(sim.lobes[hold]) != {2}                  # measured 1 to 4 lobes
