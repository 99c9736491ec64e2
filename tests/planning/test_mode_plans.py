"""The plan into the second mode that the README's pipeline makes on the default atlas,
replayed in MuJoCo at 40 links, by the robot's end effector and by the VS-060 arm's joints, and its
dynamic leg with friction between the links in both engines
(slow: about 15 minutes each; ``python -m pytest -m slow``)."""

import numpy as np
import pytest

import rotchain
from rotchain.cli import main
from rotchain.simulation.mujoco_engine import TIMESTEP
from rotchain.simulation.verdicts import MODE_SHARE, NEAR
from rotchain.simulation.planar_modes import goal_frames, planar_modes

pytest.importorskip("mujoco")


@pytest.fixture(scope="module")
def default_atlas(tmp_path_factory):
    path = tmp_path_factory.mktemp("atlas") / "atlas.h5"
    assert main(["atlas", "-o", str(path), "--quiet"]) == 0
    return path


def holds_goal(chain, goal, sim, start):
    """Whether ``sim`` spends the time from ``start`` (s) on in the configuration ``goal``'s
    mode near its shape, as a dynamic leg's ensembles judge it."""
    hold = sim.t >= start
    frames, d = goal_frames(chain, planar_modes(sim.positions[hold]), goal, NEAR)
    return frames.mean() >= MODE_SHARE and np.median(d) <= NEAR * np.abs(goal.rho).max()


def ends_in_its_goal(chain, p, sim):
    """Whether ``sim`` spends the plan's final 5 s hold in its goal's mode near its shape."""
    return holds_goal(chain, chain.configuration(*p.waypoints[-1]), sim, p.trajectory["t"][-1] - 5.0)


@pytest.fixture(scope="module")
def second_mode_plan(default_atlas, tmp_path_factory):
    out = tmp_path_factory.mktemp("plan") / "plan.json"
    args = ["plan", "--atlas", str(default_atlas), "--start", "rest", "--robot", "paper", "--dynamic", "--quiet", "-o", str(out)]
    assert main([*args, "--goal", "lobes=1", "--goal", "lobes=2"]) == 0
    return out


@pytest.mark.slow
def test_the_plan_into_the_second_mode_ends_there_in_mujoco(second_mode_plan):
    p = rotchain.Plan.load(second_mode_plan)
    model = rotchain.LumpedModel.from_metadata(p.model).with_links(40)
    sim = rotchain.simulate(model, p.waypoints[0], p.trajectory, output_dt=0.05, engine="mujoco")
    assert ends_in_its_goal(model.chain, p, sim)


@pytest.mark.slow
def test_the_arm_replays_the_plan_into_the_second_mode_in_mujoco(second_mode_plan, tmp_path, capsys):
    pytest.importorskip("pinocchio")
    from rotchain.robot.arm.export import read_joint_trajectory
    from rotchain.simulation.mujoco_arm import simulate_arm

    out = tmp_path / "joints.json"
    assert main(["arm", str(second_mode_plan), "--robot", "vs060", "-o", str(out)]) == 0
    p = rotchain.Plan.load(second_mode_plan)
    arm = rotchain.Arm.vs060()
    jt = p.joint_trajectory(arm, read_joint_trajectory(out).fixed_end)
    model = rotchain.LumpedModel.from_metadata(p.model).with_links(40)
    run = simulate_arm(arm, jt, model, p.waypoints[0], p.trajectory)
    assert run.tool_error.max() < 1e-3
    assert ends_in_its_goal(model.chain, p, run)


@pytest.mark.slow
def test_rotchain_and_mujoco_agree_on_the_dynamic_leg_with_the_largest_friction(second_mode_plan):
    from rotchain.planning import dynamic_legs as dyn

    p = rotchain.Plan.load(second_mode_plan)
    leg = p.dynamic[-1]
    traj = dyn.leg_trajectory(rotchain.Manipulator.paper(), leg["controls"], 5.0, leg["pace"])
    model = rotchain.LumpedModel.from_metadata(p.model).with_links(20)
    friction = rotchain.Uncertainty().largest_friction(20, model.chain.length)
    goal = model.chain.configuration(*p.waypoints[leg["waypoint"]])
    # MuJoCo at a quarter of its default step: at the default its first-order integration
    # leaves the chain 0.37 of the radius from the S over the hold (implicit; 0.21 with
    # implicitfast), at a quarter 0.29 (0.25), where rotchain's error-controlled rods give 0.27.
    for engine, dt in (("rotchain", None), ("mujoco", TIMESTEP / 4)):
        sim = rotchain.simulate(model, leg["launch"], traj, output_dt=0.02, engine=engine, friction=friction, dt=dt)
        assert holds_goal(model.chain, goal, sim, float(traj["t"][-1]) - 5.0), engine
