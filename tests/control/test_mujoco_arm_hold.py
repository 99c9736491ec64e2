"""The loop closed through the arm in MuJoCo: the VS-060's servos carry the chain's top on
its circle plus the correction, and the chain they move is the one the markers see."""

import pytest

import rotchain
from rotchain.control.closed_loop import held, hold
from rotchain.control.feedback import Loop
from rotchain.control.kalman import kalman
from rotchain.control.lqr import design
from rotchain.control.plant import Plant

pytest.importorskip("mujoco")
pytest.importorskip("pinocchio")


def test_the_arm_holds_the_s_within_its_limits():
    from rotchain.control.mujoco_arm_hold import hold_with_arm

    plant = Plant.at(rotchain.LumpedModel(rotchain.Chain(), links=10, mass="rods"), 11.0, 1.0, 0.6)
    loop = Loop(design(plant), kalman(plant))
    through, alone = hold_with_arm(loop, rotchain.Arm.vs060(), duration=2.0), hold(loop, duration=2.0)
    assert held(through.run) and through.run.lost is None and through.run.saturated is None
    # The servos keep the tool on the circle plus the correction to a tenth of a millimetre,
    # and the chain comes back from its 1 mm start as in rotchain's own simulator.
    assert through.tool_error.max() < 1e-4
    assert through.run.node_deviation()[50:].max() < 4e-4 and alone.node_deviation()[50:].max() < 4e-4
    assert through.run.correction()[0] == pytest.approx(alone.correction()[0], rel=0.5)
    margins = through.joints.margins()
    assert margins.within and 0.3 < margins.used["torque"].max() < 1.0


@pytest.mark.parametrize("kwargs, name", [({"duration": 0.0}, "duration"), ({"timestep": -1e-4}, "timestep"), ({"output_dt": float("nan")}, "output_dt"),
                                          ({"acceleration": -1.0}, "acceleration"), ({"lost": 0.0}, "lost")])
def test_bad_holds_through_the_arm_are_refused_by_name(kwargs, name):
    from rotchain.control.mujoco_arm_hold import hold_with_arm

    plant = Plant.at(rotchain.LumpedModel(rotchain.Chain(), links=10, mass="rods"), 11.0, 1.0, 0.6)
    with pytest.raises(ValueError, match=name):
        hold_with_arm(Loop(design(plant), kalman(plant)), rotchain.Arm.vs060(), **{"duration": 0.1, **kwargs})
