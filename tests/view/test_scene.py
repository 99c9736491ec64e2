"""What a view shows: the tensions read off the motion against the continuous chain's,
the frames kept, the plan's replay on its trajectory, the markers on the chain, the arm
at the chain's top, and the refusals of what cannot be shown."""

import json
from dataclasses import replace

import numpy as np
import pytest

import rotchain
from rotchain.view import scene
from rotchain.view.scene import Scene, thinned
from rotchain.view.sources import read
from rotchain.view.tension import link_tensions



def steady_nodes(chain, q, links, t):
    """The nodes of the continuous steady shape of ``q`` turning rigidly at the times ``t``."""
    s = np.linspace(0.0, chain.length, links + 1)
    rho, z = np.interp(s, q.s, q.rho), np.interp(s, q.s, q.z)
    a = q.omega * t[:, None]
    return np.stack([rho * np.cos(a), rho * np.sin(a), z + 0 * a], axis=-1)


@pytest.mark.parametrize("links", [10, 20, 40])
@pytest.mark.parametrize("shape", [(11.0, 1.0, 0.6), (3.0, 2.0, 0.3)], ids=["S", "bow"])
def test_the_tension_read_off_a_steady_rotation_is_the_continuous_chains(chain, links, shape):
    q = chain.configuration(*shape)
    t = np.linspace(0.0, 1.0, 101)
    T = link_tensions(t, steady_nodes(chain, q, links, t), chain)
    s = np.linspace(0.0, chain.length, links + 1)
    exact = np.interp(0.5 * (s[1:] + s[:-1]), q.s, q.tension)
    # Lumping and the second differences: well under 1 % of the largest tension.
    assert np.abs(T[1:-1] - exact).max() < 5e-3 * q.max_tension


def test_the_tension_converges_at_second_order_in_the_frames_step(chain):
    q = chain.configuration(3.0, 2.0, 0.3)
    errors = []
    for dt in (0.04, 0.02, 0.01):
        t = np.arange(0.0, 1.0 + dt / 2, dt)
        T = link_tensions(t, steady_nodes(chain, q, 40, t), chain)[len(t) // 2]
        fine = link_tensions(np.linspace(0, 1e-3, 3), steady_nodes(chain, q, 40, np.linspace(0, 1e-3, 3)), chain)[1]
        errors.append(np.abs(T - fine).max())
    assert 3.5 < errors[0] / errors[1] < 4.5 and 3.5 < errors[1] / errors[2] < 4.5


def test_a_straight_chain_gets_finite_tensions(chain):
    t = np.linspace(0.0, 1.0, 11)
    nodes = np.zeros((11, 11, 3))
    nodes[..., 2] = np.linspace(0.0, 0.5, 11)
    T = link_tensions(t, nodes, chain)
    assert np.isfinite(T).all()
    assert np.isnan(link_tensions(t[:2], nodes[:2], chain)).all()


def test_frames_are_thinned_to_the_rate_and_the_cap_and_keep_the_last():
    keep, step = thinned(np.linspace(0.0, 100.0, 10001), fps=25)
    assert step == 4 and keep[-1] == 10000 and len(keep) == 2501
    keep, step = thinned(np.linspace(0.0, 100.0, 10001), fps=100, max_frames=1000)
    assert step == 11 and len(keep) <= 1001
    with pytest.raises(ValueError, match="fps"):
        thinned(np.linspace(0, 1, 3), fps=0)


def test_a_simulations_view_follows_its_frames(bow_run):
    s = scene(bow_run, fps=25)
    assert s.step == 4 and len(s.t) == 51 and s.decimation() == "51 of 201 frames (one in 4)"
    assert np.array_equal(s.tracks[0].nodes, bow_run.positions[::4])
    r, omega, h = s.controls[10]
    q = rotchain.Chain().configuration(3.0, 2.0, 0.3)
    assert r == pytest.approx(abs(q.r), rel=1e-3) and omega == pytest.approx(q.omega, rel=1e-3) and h == pytest.approx(q.h, rel=1e-6)
    assert "0 crossings, 1 lobes" in s.captions()[10]
    assert s.frame(1.0) == 25 and s.frame(0.99) == 24


def test_times_outside_the_run_and_empty_runs_are_refused(bow_run):
    s = scene(bow_run)
    with pytest.raises(ValueError, match="outside the run, which goes from 0 to 2 s"):
        s.frame(2.5)
    empty = replace(bow_run, t=bow_run.t[:0], positions=bow_run.positions[:0], crossings=bow_run.crossings[:0], lobes=bow_run.lobes[:0])
    with pytest.raises(ValueError, match="the run is empty"):
        scene(empty)
    with pytest.raises(ValueError, match="at least one run"):
        Scene(s.t, (), "tension")
    with pytest.raises(ValueError, match="colour"):
        scene(bow_run, colour="heat")
    with pytest.raises(ValueError, match="max_frames"):
        scene(bow_run, max_frames=0)
    with pytest.raises(ValueError, match="fps"):
        scene(bow_run, fps=-1.0)
    with pytest.raises(ValueError, match="distance.*tension"):
        scene(bow_run, colour="distance")


def test_several_runs_overlay_or_stand_side_by_side(bow_run, held_run):
    four = scene([bow_run] * 4, side=True)
    a, b, c, d = four.tracks
    assert [k.name for k in four.tracks] == ["run 1", "run 2", "run 3", "run 4"]
    # On a 2 x 2 grid, each fixed end three reaches and 5 cm from the next.
    ends = np.array([k.nodes[0, 0] for k in four.tracks])
    reach = np.hypot(bow_run.positions[..., 0], bow_run.positions[..., 1]).max()
    assert np.allclose(ends, (3 * reach + 0.05) * np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]]))
    assert np.allclose(d.nodes - ends[3], a.nodes)
    with pytest.raises(ValueError, match="share their frame times"):
        scene([bow_run, held_run])


def test_a_closed_loop_run_shows_its_markers_on_the_chain_and_its_distance(held_run):
    s = scene(held_run, colour="distance")
    track = s.tracks[0]
    assert track.markers.shape == (len(s.t), len(held_run.arc_length), 3)
    # Each marker on the link its arc length falls on, in its order along the chain.
    links = track.nodes.shape[1] - 1
    for k, arc in enumerate(held_run.arc_length):
        i = min(int(arc * links), links - 1)
        a, b, m = track.nodes[:, i], track.nodes[:, i + 1], track.markers[:, k]
        f = np.einsum("fc,fc->f", m - a, b - a) / np.einsum("fc,fc->f", b - a, b - a)
        assert np.allclose(a + f[:, None] * (b - a), m, atol=1e-12) and np.allclose(f, arc * links - i)
    assert track.value.max() == pytest.approx(1e3 * held_run.node_deviation()[::s.step].max(), rel=1e-9)


def test_a_plans_replay_is_its_steady_shapes_on_its_trajectory(plan):
    s = scene(plan)
    tr = plan.trajectory
    top = s.tracks[0].nodes[:, -1]
    r = np.interp(s.t, tr["t"], tr["r"])
    # Between its samples the configuration, not the controls, is interpolated: 0.02 mm.
    assert np.allclose(np.hypot(top[:, 0], top[:, 1]), np.abs(r), atol=2e-5)
    assert np.allclose(top[:, 2], np.interp(s.t, tr["t"], tr["h"]), atol=2e-5)
    assert s.t[-1] == pytest.approx(tr["t"][-1]) and set(s.tracks[0].lobes.tolist()) == {1}


def test_the_arm_holds_the_chains_top(plan, joints):
    s = scene(plan, joints=joints)
    assert s.arm.shape == (len(s.t), 8, 3)
    assert np.abs(s.arm[:, -1] - s.tracks[0].nodes[:, -1]).max() < 1e-4


def test_files_that_hold_no_run_are_refused_by_name(tmp_path, bow_run, held_run):
    bow_run.save(tmp_path / "run.npz")
    held_run.save(tmp_path / "held.npz")
    assert isinstance(read(tmp_path / "run.npz"), rotchain.Simulation)
    back = read(tmp_path / "held.npz")
    assert np.array_equal(back.positions, held_run.positions) and np.array_equal(back.arc_length, held_run.arc_length)
    np.savez(tmp_path / "other.npz", x=np.zeros(3))
    (tmp_path / "other.json").write_text(json.dumps({"format": "rotchain-controller"}))
    (tmp_path / "run.txt").write_text("")
    for name, message in [("other.npz", "neither a simulation.*its arrays: x"), ("other.json", "neither a plan nor a joint trajectory"),
                          ("run.txt", "no simulation, closed-loop run"), ("missing.npz", "does not exist")]:
        with pytest.raises(ValueError, match=message):
            read(tmp_path / name)


def test_an_ensembles_kept_runs_are_shown_frame_by_frame_with_their_drawn_chains(bow_run):
    q = rotchain.Chain().configuration(3.0, 2.0, 0.3)
    trajectory = rotchain.Manipulator().time_parameterise([q.controls] * 2, hold=[1.0, 0.0])
    model = rotchain.LumpedModel(rotchain.Chain(), links=10)
    ensemble = rotchain.simulate_ensemble(model, q, trajectory, runs=3, windows=[(0.0, 1.0)], frames=True, uncertainty=rotchain.Uncertainty())
    s = scene(ensemble, side=True)
    frames = min(len(r.simulation.t) for r in ensemble.runs)
    assert [k.name for k in s.tracks] == ["run 1", "run 2", "run 3"] and s.source_frames == frames
    # Each run's tension is read with its own drawn chain.
    from rotchain.view.sources import _runs

    chains, _ = _runs(ensemble, None)
    assert [c.density for c in chains] == [r.draw.model.chain.density for r in ensemble.runs] and len({c.density for c in chains}) == 3
    with pytest.raises(ValueError, match="kept no frames"):
        scene(rotchain.simulate_ensemble(model, q, trajectory, runs=2, windows=[(0.0, 1.0)]))


def test_a_joint_trajectory_alone_is_the_arm_on_the_tools_circle(joints, tmp_path):
    from rotchain.view.page import figure
    from rotchain.view.still import write_png

    s = scene(joints)
    assert s.tracks == () and s.arm.shape[1:] == (8, 3) and s.t[-1] == pytest.approx(joints.t[-1])
    tool = joints.tool_positions - joints.fixed_end
    r = np.interp(s.t, joints.t, np.hypot(tool[:, 0], tool[:, 1]))
    assert np.allclose(s.controls[:, 0], r, atol=1e-4) and "the arm alone" in s.captions()[0]
    assert {t["name"] for t in figure(s)["data"]} >= {"VS-060", "the top's circle", "axis"}
    assert write_png(s, tmp_path / "arm.png", 1.0).endswith("arm.png")
    with pytest.raises(ValueError, match="alone or as the joints of a run"):
        scene(joints, joints=joints)
