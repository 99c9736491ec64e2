"""The loop closed in the rods simulator: it holds what grows alone, decays as the linear
loop says, and says when it saturates or loses the chain."""

import numpy as np
import pytest

import rotchain
from rotchain.control.closed_loop import hold
from rotchain.control.feedback import Loop
from rotchain.control.kalman import kalman
from rotchain.control.lqr import design
from rotchain.control.plant import Plant

S_SHAPE = (11.0, 1.0, 0.6)


@pytest.fixture(scope="module")
def s_loop():
    plant = Plant.at(rotchain.LumpedModel(rotchain.Chain(), links=20, mass="rods"), *S_SHAPE)
    controller = design(plant)
    return Loop(controller, kalman(plant, sampling=controller.sampling))


def test_the_loop_holds_the_s_that_is_lost_without_it(s_loop):
    held = hold(s_loop, duration=10.0)
    assert held.lost is None and held.saturated is None
    # From 1 mm to the noise's level, and the top within half a millimetre of its circle.
    assert held.node_deviation()[0] == pytest.approx(1e-3, rel=1e-2)
    assert held.node_deviation()[-100:].max() < 3e-4 and np.abs(held.deviation).max() < 1e-3
    alone = hold(s_loop, duration=10.0, acceleration=1e-12)
    # Its first command is due a period in; from then on it is cut to nothing, and the S departs.
    assert alone.saturated == pytest.approx(s_loop.controller.sampling.period) and alone.node_deviation().max() > 5e-3


def test_the_simulated_decay_is_the_linear_loops(s_loop):
    # A small start and no noise: the rods simulator and the sampled linear loop, from the
    # same start, agree on the nodes' largest deviation as the loop brings them back.
    held = hold(s_loop, duration=1.5, start=1e-4, noise=0.0)
    loop, T = s_loop.closed_loop()
    n = s_loop.controller.plant.nodes
    z = np.zeros(loop.shape[0])
    z[: 3 * n] = (held.positions[0, 1:-1] - held.steady[1:-1]).ravel()
    seen = held.node_deviation()
    per_frame = int(round(0.02 / T))
    predicted = []
    for _ in range(len(seen)):
        predicted.append(np.linalg.norm(z[: 3 * n].reshape(n, 3), axis=1).max())
        z = np.linalg.matrix_power(loop, per_frame) @ z
    assert seen[-1] < 0.5 * seen[0]
    for f in (10, 25, 50, 74):
        assert seen[f] == pytest.approx(predicted[f], rel=0.1), f


def test_a_saturated_or_lost_loop_says_when(s_loop):
    weak = hold(s_loop, duration=1.0, acceleration=1e-3)
    assert weak.saturated is not None and 0.0 <= weak.saturated < 0.1
    # Without its correction the chain leaves 3 mm within seconds: the run stops there.
    gone = hold(s_loop, duration=5.0, acceleration=1e-12, lost=3e-3)
    assert gone.lost is not None and 0.5 < gone.lost < 5.0 and gone.t[-1] <= gone.lost + 0.02


def test_the_loop_holds_the_s_over_the_uncertainty(s_loop):
    from rotchain.control.closed_loop import held, hold_ensemble

    runs = hold_ensemble(s_loop, runs=4, duration=5.0)
    assert all(held(r) for r in runs)
    # Each drew its own chain: lengths, link counts and frictions differ.
    assert len({r.positions.shape[1] for r in runs}) == 2 or len({round(float(r.steady[-1, 2]), 9) for r in runs}) > 1
    distance, acceleration = runs[0].correction()
    assert 0 < distance < 1e-3 and 0 < acceleration < 1.0
    alone = hold_ensemble(s_loop, runs=2, duration=5.0, acceleration=0.0)
    assert not any(held(r) for r in alone)


def test_bad_input_is_refused(s_loop):
    with pytest.raises(ValueError, match="lost"):
        hold(s_loop, duration=0.1, lost=0.0)
    with pytest.raises(ValueError, match="link_model"):
        hold(s_loop, duration=0.1, link_model="strings")
    with pytest.raises(ValueError, match="duration"):
        hold(s_loop, duration=-1.0)
    with pytest.raises(ValueError, match="acceleration"):
        hold(s_loop, duration=0.1, acceleration=-1.0)
    for bad in (-1e-3, np.nan, np.inf):
        with pytest.raises(ValueError, match="start"):
            hold(s_loop, duration=0.1, start=bad)
    with pytest.raises(ValueError, match="step"):
        s_loop.delay_margin(step=0.0)
    with pytest.raises(ValueError, match="not both"):
        hold(s_loop, duration=0.1, model=rotchain.LumpedModel(rotchain.Chain(), links=40, mass="rods"), draw=rotchain.Uncertainty().draw(s_loop.controller.plant.model, 0, 0))
