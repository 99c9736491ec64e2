"""The basin of a schedule: the start deviations its loop still brings back."""

import numpy as np
import pytest
from conftest import steady_run

import rotchain
from rotchain.control.basin import basin, slowest_mode
from rotchain.control.plant import Plant
from rotchain.control.schedule import gain_schedule
from rotchain.control.tracking import settled, track
from rotchain.robot.end_effector import trajectory_columns
from rotchain.robot.trajectory import Trajectory
from rotchain.simulation.start_state import start_state

MODEL = rotchain.LumpedModel(rotchain.Chain(), links=10, mass="rods")
S = (11.0, 1.0, 0.6)


def steady(seconds: float) -> Trajectory:
    return steady_run(MODEL, S, seconds)


def test_the_slowest_mode_grows_in_the_simulation_at_the_plants_rate():
    # Measured: the plant along the steady run grows at 1.64 1/s at 10 links (the lumped
    # model's lambda_max is 0.27 there; the two meet at 40 links, 1.46 and 1.42), and a
    # chain started 10 um along the mode grows at 1.59 1/s from 1 to 3 s.
    loops, run = gain_schedule(MODEL, [S], [0.0]), steady(3.0)
    shape = slowest_mode(loops, run)
    assert shape.shape == (MODEL.links + 1, 3) and np.all(shape[[0, -1]] == 0)
    assert np.linalg.norm(shape, axis=1).max() == pytest.approx(1.0)
    values = np.linalg.eigvals(Plant.along(MODEL, S, run, [0.0])[0].chain_part()[0])
    growth = max(v.real for v in values if abs(v) < 1e3)
    x0, v0 = start_state(MODEL, S, run, "rods")
    ends = [MODEL._core.run_plants(np.ascontiguousarray(x), v0, trajectory_columns(run), [1.0, 3.0]) for x in (x0, x0 + 1e-5 * shape)]
    apart = [np.linalg.norm(np.asarray(a["positions"]) - np.asarray(b["positions"]), axis=1).max() for a, b in zip(*ends)]
    assert np.log(apart[1] / apart[0]) / 2.0 == pytest.approx(growth, rel=0.1)


def test_the_basin_brackets_the_deviations_the_loop_brings_back():
    # The S grows alone at 0.27 1/s; the loop brings it back from a few millimetres along
    # its growing mode but not from many centimetres. The bracket's ends are checked by
    # running them again.
    loops, run = gain_schedule(MODEL, [S], [0.0]), steady(3.0)
    b = basin(loops, run, S, hold=2.0, largest=0.2, steps=4)
    assert b.failed is not None and 0.002 < b.held < b.failed <= 0.2 and b.failed - b.held == pytest.approx(0.2 / 16)
    assert b.runs == 5
    assert settled(track(loops, run, hold=2.0, kick=b.held * b.shape), MODEL.chain, S, 2.0)
    try:
        beyond = track(loops, run, hold=2.0, kick=b.failed * b.shape)
        assert not settled(beyond, MODEL.chain, S, 2.0)
    except rotchain.ConvergenceError:
        pass


def test_bad_options_are_refused():
    loops, run = gain_schedule(MODEL, [S], [0.0]), steady(1.0)
    with pytest.raises(ValueError, match="largest"):
        basin(loops, run, S, hold=1.0, largest=0.0)
    with pytest.raises(ValueError, match="hold"):
        basin(loops, run, S, hold=float("nan"))
    with pytest.raises(ValueError, match="steps"):
        basin(loops, run, S, hold=1.0, steps=-1)
    with pytest.raises(ValueError, match="shape"):
        basin(loops, run, S, hold=1.0, shape=np.zeros((3, 3)))
    kick = np.ones((MODEL.links + 1, 3))
    with pytest.raises(ValueError, match="kick"):
        track(loops, run, kick=kick)
