"""Loops along a run, and schedules joined end to end."""

import numpy as np
import pytest
from conftest import steady_run

import rotchain
from rotchain.control.run_schedule import run_schedule
from rotchain.control.schedule import gain_schedule
from rotchain.control.sensing import on_links
from rotchain.control.tracking import settled, track
from rotchain.robot.trajectory import Trajectory

MODEL = rotchain.LumpedModel(rotchain.Chain(), links=10, mass="rods")
S = (11.0, 1.0, 0.6)


def steady(seconds: float) -> Trajectory:
    return steady_run(MODEL, S, seconds)


def test_loops_along_a_run_bring_back_a_chain_kicked_off_it():
    # The S grows alone. A kick of the rotation speed (0.1 rad/s for 0.5 s) that the loops'
    # run does not have: measured, the chain alone ends 35 mm from the S, and with the loops
    # along the steady run 0.16 mm.
    assert MODEL.lambda_max(*S) > 0.2
    run = steady(6.0)
    t = run["t"]
    kick = np.where((t > 0.5) & (t < 1.0), 0.1 * np.sin(2 * np.pi * (t - 0.5)) ** 2, 0.0)
    kicked = Trajectory(t, run["r"], run["omega"] + kick, run["h"])
    loops = run_schedule(MODEL, S, run, [0.0, 2.0, 4.0])
    assert loops.growth.max() < 0 and np.nanmax(loops.between) < 0
    held = track(loops, kicked, lost=0.1)
    assert settled(held, MODEL.chain, S, 2.0)
    alone = rotchain.simulate(MODEL, S, kicked, output_dt=0.05)
    assert np.linalg.norm(alone.rotating[-1] - held.steady, axis=1).max() > 0.02


def test_the_reference_is_the_nominal_runs_markers():
    s = MODEL.chain.configuration(*S)
    t = np.linspace(0.0, 0.5, 51)
    ramp = Trajectory(t, np.full_like(t, s.r), s.omega + t, np.full_like(t, s.h))
    loops = run_schedule(MODEL, S, ramp, [0.0, 0.25])
    nominal = rotchain.simulate(MODEL, S, ramp, output_dt=0.01)
    k = int(np.argmin(np.abs(loops.reference_t - 0.3)))
    assert np.allclose(loops.reference[k], on_links(loops.markers.positions, nominal.rotating[np.argmin(np.abs(nominal.t - loops.reference_t[k]))]), atol=1e-9)
    assert loops.starts.tolist() == [0.0, 0.25] and np.isnan(loops.between[-1])


def test_schedules_join_with_the_reference_handed_over():
    a = gain_schedule(MODEL, [S], [0.0])
    unshifted = gain_schedule(MODEL, [(11.0, 1.05, 0.6)], [0.0])
    b = unshifted.shifted(2.0)
    joined = a.followed_by(b)
    assert joined.starts.tolist() == [0.0, 2.0] and joined.transfers[0].shape == (b.systems[0][0].shape[0], a.systems[0][0].shape[0])
    assert np.all(np.diff(joined.reference_t) > 0) and np.array_equal(joined.reference[-1], b.reference[-1])
    gap = a.followed_by(b, let_go=1.0)
    assert gap.starts.tolist() == [0.0, 1.0, 2.0] and not np.any(gap.systems[1][2])
    for let_go, then in ((None, unshifted), (3.0, b), (0.0, b)):
        with pytest.raises(ValueError, match="let_go"):
            a.followed_by(then, let_go)
    for dt in (-1.0, float("nan"), float("inf")):
        with pytest.raises(ValueError, match="dt"):
            b.shifted(dt)


@pytest.mark.parametrize("times", [[], [0.5, 0.2], [-0.1], [0.0, 9.0], [float("nan")]])
def test_times_off_the_run_are_refused(times):
    with pytest.raises(ValueError, match="times"):
        run_schedule(MODEL, S, steady(1.0), times)
