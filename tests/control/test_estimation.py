"""What the robot sees and the estimator that rebuilds the state from it, and the loop
closed through them."""

import numpy as np
import pytest

import rotchain
from rotchain.control.controllability import modal_reach
from rotchain.control.feedback import Loop
from rotchain.control.kalman import kalman
from rotchain.control.lqr import design
from rotchain.control.plant import Plant
from rotchain.control.sensing import Markers, visibility

S_SHAPE = (11.0, 1.0, 0.6)


@pytest.fixture(scope="module")
def s_plant():
    return Plant.at(rotchain.LumpedModel(rotchain.Chain(), links=20, mass="rods"), *S_SHAPE)


def test_a_marker_reads_its_link_between_the_nodes_either_side(s_plant):
    rows = Markers((0.5, 1.0, 0.025)).rows(s_plant)
    state = np.zeros(s_plant.states)
    n = s_plant.nodes
    state[: 3 * n] = np.arange(3 * n, dtype=float)          # node i's coordinate a at 3 (i - 1) + a
    state[6 * n:6 * n + 3] = [7.0, 8.0, 9.0]                 # the top's deviation
    seen = (rows @ state).reshape(3, 3)
    assert np.allclose(seen[0], state[3 * 9:3 * 9 + 3])     # s = 0.5 of 20 links: node 10
    assert np.allclose(seen[1], [7.0, 8.0, 9.0])             # the top
    assert np.allclose(seen[2], 0.5 * state[0:3])            # halfway up the first link
    with pytest.raises(ValueError, match="markers = 21 is outside its allowed range \\[1, 20\\]"):
        Markers.even(21).rows(s_plant)


def test_the_markers_see_the_growing_mode(s_plant):
    growing = [m for m in modal_reach(s_plant, slower_than=1e3) if m.growth > 0]
    seen = visibility(s_plant, Markers.even(1), [m.shape for m in growing])
    assert np.all(seen > 0.1)
    # A marker at the fixed end sees nothing.
    assert np.allclose(visibility(s_plant, Markers((1e-9,)), [m.shape for m in growing]), 0, atol=1e-7)
    assert visibility(s_plant, Markers.even(1), []).shape == (0,)


@pytest.mark.parametrize("count", [1, 3, 5])
def test_the_loop_through_the_estimator_holds_the_s(s_plant, count):
    controller = design(s_plant)
    loop = Loop(controller, kalman(s_plant, Markers.even(count), controller.sampling))
    assert loop.growth() < 0
    assert loop.delay_margin(longest=0.05) > 0.005


def test_the_estimator_converges_on_its_own(s_plant):
    f = kalman(s_plant)
    assert np.max(np.abs(np.linalg.eigvals(f.Phi - f.gain @ f.C))) < 1
    # It models every bending mode, more than the controller acts on.
    assert f.reduced.slow > design(s_plant).reduced.slow


def test_bad_markers_and_noises_are_refused(s_plant):
    for positions in ((), (0.0,), (1.5,), (0.5, -0.1)):
        with pytest.raises(ValueError, match="positions"):
            Markers(positions)
    with pytest.raises(ValueError, match="noise"):
        Markers((0.5,), noise=0.0)
    with pytest.raises(ValueError, match="count"):
        Markers.even(0)
    for kwargs, name in (({"disturbance": 0.0}, "disturbance"), ({"top_noise": -1.0}, "top_noise")):
        with pytest.raises(ValueError, match=name):
            kalman(s_plant, **kwargs)
    other = Plant.at(rotchain.LumpedModel(rotchain.Chain(), links=10), *S_SHAPE)
    with pytest.raises(ValueError, match="same plant"):
        Loop(design(s_plant), kalman(other))
