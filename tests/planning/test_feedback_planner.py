"""Plans with feedback: walks through what the closed loop holds, their sampling and
timing, the search, and the plan file that carries the gain schedule."""

import json

import numpy as np
import pytest

import rotchain
from rotchain.control.held_atlas import held_atlas
from rotchain.planning.feedback_planner import plan_with_feedback
from rotchain.control.schedule import OMEGA_STEP
from rotchain.planning.held_walk import sample_walk, walk_times, walk_trajectory
from rotchain.planning.plans import Plan

MODEL = rotchain.LumpedModel(rotchain.Chain(), links=10, mass="rods")


@pytest.fixture(scope="module")
def atlas():
    open_loop = rotchain.sweep(MODEL, np.linspace(10.0, 11.0, 3), np.linspace(0.8, 1.0, 3), [0.55, 0.6], progress=False)
    return held_atlas(open_loop, progress=False)


def test_a_walk_steps_at_most_its_step_and_runs_from_rest_to_rest_within_its_speed():
    walk = sample_walk(MODEL, [(10.0, 0.8, 0.55), (11.0, 1.0, 0.6), (11.0, 1.0, 0.55)], step=1e-3)
    assert walk.moves().max() <= 1e-3 and np.abs(np.diff(np.log(walk.controls[:, 1]))).max() <= OMEGA_STEP
    assert walk.corners[0] == 0 and walk.corners[-1] == len(walk.configurations) - 1
    t = walk_times(walk, rotchain.Manipulator(), speed=2e-3, acceleration=1e-3)
    speed = walk.moves() / np.diff(t)
    assert np.all(np.diff(t) > 0) and speed.max() <= 2e-3 * (1 + 1e-9)
    # From rest: the first and last steps are the slowest of their neighbourhoods.
    assert speed[0] < speed[len(speed) // 2] and speed[-1] < speed[len(speed) // 2]


def test_a_plan_walks_through_shapes_the_chain_cannot_hold_alone(atlas, tmp_path):
    p = plan_with_feedback(atlas, (10.0, 0.8, 0.55), (11.0, 1.0, 0.6), rotchain.Manipulator(), hold=1.0)
    assert p.found and max(p.leg_lambda) > 0 and p.gain_schedule().held
    p.save(tmp_path / "plan.json")
    back = Plan.load(tmp_path / "plan.json")
    s = back.gain_schedule()
    # A loop holds the samples after its own while it holds their plants: fewer loops than samples, a reference at each.
    assert back.feedback["legs"] == p.feedback["legs"] and len(s.systems) < p.feedback["samples"] == len(s.reference_t)


def test_a_plan_file_with_a_broken_schedule_is_refused_by_name(atlas, tmp_path):
    p = plan_with_feedback(atlas, (10.0, 0.8, 0.55), (11.0, 1.0, 0.6), rotchain.Manipulator(), hold=1.0)
    p.save(tmp_path / "plan.json")
    doc = json.loads((tmp_path / "plan.json").read_text())
    doc["feedback"]["controllers"] = doc["feedback"]["controllers"][:-1]
    (tmp_path / "short.json").write_text(json.dumps(doc))
    with pytest.raises(ValueError, match="controllers do not match"):
        Plan.load(tmp_path / "short.json")
    doc = json.loads((tmp_path / "plan.json").read_text())
    doc["model"]["chain"]["length"] = 0.7
    (tmp_path / "other.json").write_text(json.dumps(doc))
    with pytest.raises(ValueError, match="designed for the chain"):
        Plan.load(tmp_path / "other.json")
    (tmp_path / "cut.json").write_text((tmp_path / "plan.json").read_text()[:5000])
    with pytest.raises(ValueError, match="not a readable plan"):
        Plan.load(tmp_path / "cut.json")


def test_planning_with_feedback_needs_a_closed_loop_atlas_and_a_held_goal(atlas):
    open_loop = rotchain.sweep(MODEL, [10.0, 11.0], [0.8, 1.0], [0.6], progress=False)
    with pytest.raises(ValueError, match="closed-loop atlas"):
        plan_with_feedback(open_loop, (10.0, 0.8, 0.6), (11.0, 1.0, 0.6), rotchain.Manipulator())
    with pytest.raises(ValueError, match="speed"):
        plan_with_feedback(atlas, (10.0, 0.8, 0.55), (11.0, 1.0, 0.6), rotchain.Manipulator(), speed=0.0)
    with pytest.raises(ValueError, match="outside the atlas"):
        plan_with_feedback(atlas, (10.0, 0.8, 0.55), (30.0, 1.0, 0.6), rotchain.Manipulator())
    for name, bad in (("hold", -1.0), ("step", 0.0), ("acceleration", np.nan), ("links", 1), ("max_rounds", 0)):
        with pytest.raises(ValueError, match=name):
            plan_with_feedback(atlas, (10.0, 0.8, 0.55), (11.0, 1.0, 0.6), rotchain.Manipulator(), **{name: bad})


def test_bad_walk_input_is_refused_by_name():
    with pytest.raises(ValueError, match="step"):
        sample_walk(MODEL, [(10.0, 0.8, 0.55), (11.0, 1.0, 0.6)], step=-1e-3)
    with pytest.raises(ValueError, match="waypoints"):
        sample_walk(MODEL, [(10.0, 0.8, 0.55)])
    walk = sample_walk(MODEL, [(10.0, 0.8, 0.55), (11.0, 1.0, 0.6)])
    with pytest.raises(ValueError, match="speed"):
        walk_times(walk, rotchain.Manipulator(), speed=0.0)
    times = walk_times(walk, rotchain.Manipulator())
    with pytest.raises(ValueError, match="dt"):
        walk_trajectory(walk, MODEL.chain, times, dt=0.0)
    with pytest.raises(ValueError, match="hold"):
        walk_trajectory(walk, MODEL.chain, times, hold=np.inf)


def test_a_refined_walk_takes_a_sample_halfway_and_keeps_its_corners():
    walk = sample_walk(MODEL, [(10.0, 0.8, 0.55), (11.0, 1.0, 0.6), (11.0, 1.0, 0.55)])
    finer = walk.refined(MODEL, np.array([0, len(walk.configurations) - 2]))
    assert len(finer.configurations) == len(walk.configurations) + 2
    assert np.allclose(finer.configurations[1], 0.5 * (walk.configurations[0] + walk.configurations[1]))
    assert [tuple(finer.configurations[k]) for k in finer.corners] == [tuple(walk.configurations[k]) for k in walk.corners]
    assert finer.moves().max() <= walk.moves().max()


def test_a_schedule_still_failing_after_its_refinements_is_no_plan(atlas, monkeypatch):
    import rotchain.control.schedule as schedule
    import rotchain.planning.feedback_planner as planner

    # A bound no loop meets: every refinement fails, and the last refined walk is judged.
    monkeypatch.setattr(schedule, "BETWEEN", -1.0)
    monkeypatch.setattr(planner, "REFINEMENTS", 1)
    p = plan_with_feedback(atlas, (10.0, 0.8, 0.55), (11.0, 1.0, 0.6), rotchain.Manipulator(), hold=1.0)
    assert not p.found and "does not hold the chain" in p.reason


def test_a_walk_with_a_sample_no_loop_can_be_designed_at_fails_its_leg_and_the_search_goes_on(atlas, monkeypatch):
    import rotchain.planning.feedback_planner as planner
    from rotchain._core import ConvergenceError
    from rotchain.control.schedule import Unschedulable

    real, tries = planner.gain_schedule, []

    def failing_once(model, configurations, *args, **kwargs):
        tries.append(len(configurations))
        if len(tries) == 1:
            raise Unschedulable(np.asarray(configurations)[0], ConvergenceError("did not converge: equilibrium with air"))
        return real(model, configurations, *args, **kwargs)

    monkeypatch.setattr(planner, "gain_schedule", failing_once)
    direct = plan_with_feedback(atlas, (10.0, 0.8, 0.55), (11.0, 1.0, 0.6), rotchain.Manipulator(), hold=1.0)
    # The first walk's first leg failed: the plan goes round it.
    assert direct.found and len(tries) >= 2 and len(direct.waypoints) > 2


def test_a_plan_passes_its_goals_in_order(atlas):
    p = plan_with_feedback(atlas, (10.0, 0.8, 0.55), (11.0, 1.0, 0.6), rotchain.Manipulator(), hold=1.0, via=[(10.0, 1.0, 0.55)])
    assert p.found and [p.waypoints[k] for k in p.goals] == [(10.0, 1.0, 0.55), (11.0, 1.0, 0.6)]
    assert p.trajectory["waypoint_times"].size == len(p.waypoints)
    with pytest.raises(ValueError, match="goal"):
        plan_with_feedback(atlas, (10.0, 0.8, 0.55), (11.0, 1.0, 0.6), rotchain.Manipulator(), via=[(99.0, 1.0, 0.55)])
