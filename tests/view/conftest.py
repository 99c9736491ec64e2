"""Runs to view: a simulated hold of a bow, a closed-loop hold of the S, a plan's replay
and the VS-060's joints along that plan."""

import pytest

import rotchain
from rotchain.control.closed_loop import hold
from rotchain.control.feedback import Loop
from rotchain.control.kalman import kalman
from rotchain.control.lqr import design
from rotchain.control.plant import Plant

MODEL = rotchain.LumpedModel(rotchain.Chain(), links=10, mass="rods")


@pytest.fixture(scope="session")
def bow_run():
    q = rotchain.Chain().configuration(3.0, 2.0, 0.3)
    trajectory = rotchain.Manipulator().time_parameterise([q.controls] * 2, hold=[2.0, 0.0])
    return rotchain.simulate(MODEL, q, trajectory, output_dt=0.01)


@pytest.fixture(scope="session")
def held_run():
    plant = Plant.at(MODEL, 11.0, 1.0, 0.6)
    c = design(plant)
    return hold(Loop(c, kalman(plant, sampling=c.sampling)), duration=4.0)


@pytest.fixture(scope="session")
def plan():
    waypoints = [(3.0, 2.0, 0.3), (3.5, 2.2, 0.45)]
    trajectory = rotchain.quasi_static_trajectory(MODEL, rotchain.Manipulator(), waypoints, hold=[0.0, 2.0])
    return rotchain.Plan(waypoints, [1], [0.0], trajectory, None, model=MODEL.to_metadata())


@pytest.fixture(scope="session")
def joints(plan):
    pytest.importorskip("pinocchio")
    arm = rotchain.robot.arm.Arm.vs060()
    return plan.joint_trajectory(arm)

