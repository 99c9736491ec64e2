"""The gain schedule: loops along a path, the estimate carried between them, the checks
between configurations, the record a plan file keeps, and runs tracking a walk."""

import numpy as np
import pytest

import rotchain
from rotchain.control.closed_loop import held
from rotchain.control.kalman import DISTURBANCE
from rotchain.control.lqr import Weights
from rotchain.control.plant import Plant
from rotchain.control.sampled import Sampling
from rotchain.control.schedule import BETWEEN, GainSchedule, _designed, decoded, gain_schedule
from rotchain.control.sensing import Markers
from rotchain.control.tracking import track
from rotchain.planning.held_walk import sample_walk, walk_times, walk_trajectory

MODEL = rotchain.LumpedModel(rotchain.Chain(), links=10, mass="rods")
#: Two configurations of the S, unstable alone, and one stable alone.
S, S_NEXT, STABLE = (11.0, 1.0, 0.6), (11.0, 1.05, 0.6), (3.69, 1.13, 0.249)


def test_the_estimate_carried_over_is_the_same_chain_state():
    s = gain_schedule(MODEL, [S, S_NEXT], [0.0, 1.0])
    from rotchain.control.feedback import Loop
    from rotchain.control.kalman import kalman
    from rotchain.control.lqr import design
    loops = [Loop(design(p), kalman(p)) for p in (Plant.at(MODEL, *S), Plant.at(MODEL, *S_NEXT))]
    k0, k1 = (loop.estimator.Phi.shape[0] for loop in loops)
    # A state in the first loop's slow span is the same full state in the second's.
    r0 = np.random.default_rng(0).normal(size=k0)
    x = loops[0].estimator.reduced.lift @ r0
    r1 = s.transfers[0][:k1, :k0] @ r0
    assert np.linalg.norm(loops[1].estimator.reduced.lift @ r1 - x) < 0.05 * np.linalg.norm(x)


def test_loops_hold_each_configuration_and_the_plant_between():
    s = gain_schedule(MODEL, [S, S_NEXT], [0.0, 2.0])
    assert s.held and np.all(s.growth < 1e-4) and s.between[0] * 1.0 < 0.01
    assert s.starts.tolist() == [0.0, 1.0] and s.reference.shape == (2, 5, 3)


def test_a_loop_holds_the_samples_after_its_own_while_it_holds_their_plants():
    walk = sample_walk(MODEL, [S, (11.0, 1.2, 0.6)], step=5e-4)
    times = walk_times(walk, rotchain.Manipulator())
    s = gain_schedule(MODEL, walk.configurations, times)
    assert s.held and 2 <= len(s.systems) < len(walk.configurations) and np.array_equal(s.reference_t, times)
    assert np.array_equal(s.configurations, walk.configurations[s.loop_samples()])
    # Each loop, checked afresh on every plant of its span (its samples and those halfway between), over its dwell.
    dwell = np.diff(np.append(s.starts, times[-1]))
    for k, q in enumerate(s.configurations[:-1]):
        d = _designed(MODEL, q, Sampling(), Markers.even(), Weights(), DISTURBANCE, {})
        inside = (times >= s.starts[k]) & (times < s.starts[k + 1])
        span = walk.configurations[inside]
        plants = [*span, *(0.5 * (span[:-1] + span[1:])), 0.5 * (span[-1] + walk.configurations[np.flatnonzero(inside)[-1] + 1])]
        worst = max(d.loop.growth(plant=Plant.at(MODEL, *p)) for p in plants)
        assert worst * dwell[k] <= BETWEEN and worst == pytest.approx(max(s.between[k], s.growth[k]), rel=1e-6, abs=1e-9)


def test_a_loop_where_the_chain_holds_itself_and_the_loop_would_not_only_watches():
    s = gain_schedule(MODEL, [STABLE, S], [0.0, 1.0])
    A, B, C, D = s.systems[0]
    assert rotchain.LumpedModel(rotchain.Chain(), links=10, mass="rods").lambda_max(*STABLE) < 0
    assert not np.any(C) and not np.any(D) and np.any(s.systems[1][2])


def test_the_record_reads_back_and_refuses_what_does_not_fit():
    s = gain_schedule(MODEL, [S, S_NEXT], [0.0, 1.0])
    record = s.to_record()
    back = GainSchedule.from_record(record, MODEL.to_metadata())
    assert all(np.array_equal(a, b) for x, y in zip(s.systems, back.systems) for a, b in zip(x, y))
    other = rotchain.LumpedModel(rotchain.Chain(length=0.6), links=10).to_metadata()
    with pytest.raises(ValueError, match="designed for the chain"):
        GainSchedule.from_record(record, other)
    with pytest.raises(ValueError, match="incomplete or truncated"):
        GainSchedule.from_record({k: v for k, v in record.items() if k != "transfers"})
    fewer = {**record, "markers": {"arc_length": [0.5, 1.0], "noise": 2e-4}}
    with pytest.raises(ValueError, match="does not fit its 2 markers"):
        GainSchedule.from_record(fewer)
    with pytest.raises(ValueError, match="version"):
        GainSchedule.from_record({**record, "version": 99})
    with pytest.raises(ValueError, match="not base64"):
        GainSchedule.from_record({**record, "transfers": [{**record["transfers"][0], "float64": "not base64!"}]})
    cut = {**record, "transfers": [{**record["transfers"][0], "float64": record["transfers"][0]["float64"][:16]}]}
    with pytest.raises(ValueError, match="entries, not the"):
        GainSchedule.from_record(cut)
    # A record of version 1 keeps its matrices as lists, and still reads.
    lists = {**record, "version": 1, "controllers": [{k: decoded(m).tolist() for k, m in c.items()} for c in record["controllers"]],
             "transfers": [decoded(m).tolist() for m in record["transfers"]]}
    old = GainSchedule.from_record(lists)
    assert all(np.array_equal(a, b) for x, y in zip(s.systems, old.systems) for a, b in zip(x, y))


def test_a_walk_through_the_s_is_tracked_to_its_end(tmp_path):
    walk = sample_walk(MODEL, [S, S_NEXT])
    times = walk_times(walk, rotchain.Manipulator())
    s = gain_schedule(MODEL, walk.configurations, times)
    run = track(s, walk_trajectory(walk, MODEL.chain, times, hold=3.0))
    assert run.lost is None and held(run)
    # Alone, the S is lost.
    assert MODEL.lambda_max(*S) > 0
    # At constant rotation speed the inertial correction is the commanded one plus the turning frame's terms.
    w = np.array([0.0, 0.0, run.omega])
    assert np.allclose(run.inertial_correction(), run.command + 2 * np.cross(w, run.rate) + np.cross(w, np.cross(w, run.deviation)), rtol=1e-3, atol=1e-6)
    from rotchain import plots
    assert plots.corrections(run, str(tmp_path / "c.png")).endswith("c.png") and plots.held_animation(run, str(tmp_path / "h.gif"), frames=4).endswith("h.gif")


def test_bad_tracking_input_is_refused_by_name():
    walk = sample_walk(MODEL, [S, S_NEXT])
    times = walk_times(walk, rotchain.Manipulator())
    s = gain_schedule(MODEL, walk.configurations, times)
    tr = walk_trajectory(walk, MODEL.chain, times)
    with pytest.raises(ValueError, match="hold"):
        track(s, tr, hold=-1.0)
    with pytest.raises(ValueError, match="link_model"):
        track(s, tr, link_model="strings")
    with pytest.raises(ValueError, match="start"):
        track(s, tr, start=(11.0, 1.0))
    from rotchain.control.tracking_robustness import sensing_robustness, tracking_robustness
    with pytest.raises(ValueError, match="runs"):
        tracking_robustness(s, tr, S_NEXT, 1.0, runs=0, progress=False)
    with pytest.raises(ValueError, match="hold"):
        tracking_robustness(s, tr, S_NEXT, -1.0, progress=False)
    with pytest.raises(ValueError, match="latency"):
        sensing_robustness(s, tr, S_NEXT, 1.0, latencies=[-0.01], runs=1)
    with pytest.raises(ValueError, match="rate"):
        sensing_robustness(s, tr, S_NEXT, 1.0, rates=[0.0], runs=1)
    from rotchain.control.mujoco_loop import track_in_mujoco
    with pytest.raises(ValueError, match="links"):
        track_in_mujoco(s, tr, links=1)
    with pytest.raises(ValueError, match="times"):
        gain_schedule(MODEL, [S, S_NEXT], [0.0, 0.0])


def test_a_schedule_names_the_configuration_where_no_loop_converges():
    from rotchain import ConvergenceError
    from rotchain.control.schedule import Unschedulable

    model = rotchain.LumpedModel(rotchain.Chain(), links=20, mass="rods")
    bad = (21.55312236949403, 2.6364018941322325, 0.8997317478963287)
    with pytest.raises(Unschedulable, match="no loop at") as caught:
        gain_schedule(model, [bad, (21.6, 2.64, 0.9)], [0.0, 1.0])
    assert np.allclose(caught.value.configuration, bad) and isinstance(caught.value, ConvergenceError)
