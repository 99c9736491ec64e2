"""The loop closed in MuJoCo on the same signals: it holds the S as rotchain's simulator
does, and the capsule chain departs without it."""

import pytest

import rotchain
from rotchain.control.closed_loop import held, hold
from rotchain.control.feedback import Loop
from rotchain.control.kalman import kalman
from rotchain.control.lqr import design
from rotchain.control.plant import Plant

pytest.importorskip("mujoco")


@pytest.fixture(scope="module")
def s_loop():
    plant = Plant.at(rotchain.LumpedModel(rotchain.Chain(), links=10, mass="rods"), 11.0, 1.0, 0.6)
    controller = design(plant)
    return Loop(controller, kalman(plant, sampling=controller.sampling))


def test_mujoco_holds_the_s_as_rotchain_does(s_loop):
    from rotchain.control.mujoco_hold import hold_in_mujoco

    capsules, rods = hold_in_mujoco(s_loop, duration=2.0), hold(s_loop, duration=2.0)
    assert held(capsules) and held(rods) and capsules.lost is None and capsules.saturated is None
    # Both bring the 1 mm start down to the noise's level within a second, and correct alike.
    assert capsules.node_deviation()[50:].max() < 4e-4 and rods.node_deviation()[50:].max() < 4e-4
    assert capsules.correction()[0] == pytest.approx(rods.correction()[0], rel=0.5)
    alone = hold_in_mujoco(s_loop, duration=2.0, acceleration=1e-12)
    assert not held(alone) and alone.saturated is not None


def test_mujoco_holds_the_third_mode_against_friction():
    # The shape friction makes unstable, held by a loop designed with that friction. Integrated
    # by implicitfast instead of implicit, MuJoCo's chain leaves it by 29 mm in these 15 s.
    from rotchain.control.mujoco_hold import hold_in_mujoco

    model = rotchain.LumpedModel(rotchain.Chain(), links=20, mass="rods")
    largest = rotchain.Uncertainty().largest_friction(20, model.chain.length)
    rubbing = model.with_friction(largest)
    assert rubbing.lambda_max(37.31, 7.517, 0.317) > 0
    plant = Plant.at(rubbing, 37.31, 7.517, 0.317)
    run = hold_in_mujoco(Loop(design(plant), kalman(plant)), duration=15.0, friction=largest)
    assert held(run) and run.node_deviation()[-50:].max() < 1e-3
