"""The closed-loop atlas: the Rust core's loops against scipy's, the reduced check against
the full one, and the verdicts carried in the atlas and its files."""

import numpy as np
import pytest

import rotchain
from rotchain.control.feedback import Loop
from rotchain.control.held_atlas import held_atlas
from rotchain.control.kalman import DISTURBANCE, TOP_NOISE, kalman
from rotchain.control.lqr import Weights, design
from rotchain.control.plant import Plant
from rotchain.control.sensing import Markers

#: The S, a bow the default loop loses at 10 links, a first-mode shape and a third-mode one.
CONFIGURATIONS = np.array([(11.0, 1.0, 0.6), (3.0, 2.0, 0.3), (20.0, 5.0, 0.5), (37.31, 7.517, 0.317)])


@pytest.fixture(scope="module")
def model():
    return rotchain.LumpedModel(rotchain.Chain(), links=10, mass="rods")


def core_sweep(model, check, margin=None, configurations=CONFIGURATIONS, weights=Weights()):
    m = Markers.even()
    return model._core.held_sweep(configurations, 200.0, 0.01, weights.values, list(m.positions), (m.noise, TOP_NOISE, DISTURBANCE), check, margin)


@pytest.mark.parametrize("weights", [Weights(), Weights(vertical=2e-4)])
def test_the_core_loop_is_scipys_loop(model, weights):
    # The full check's growth is led by the stiff axial modes, whose real parts rounding
    # leaves uncertain by about 1e-5 1/s; beyond that the two must agree closely.
    core = core_sweep(model, "full", weights=weights)["growth"]
    for q, g in zip(CONFIGURATIONS, core):
        plant = Plant.at(model, *q)
        reference = Loop(design(plant, weights), kalman(plant)).growth()
        assert abs(g - reference) <= max(1e-3 * abs(reference), 2e-6), (q, g, reference)
    assert core[1] > 1e-3  # the bow at (3, 2, 0.3) is lost by both


def test_the_reduced_check_keeps_the_loops_verdict(model):
    full, reduced = core_sweep(model, "full")["growth"], core_sweep(model, "reduced")["growth"]
    assert np.array_equal(full <= 1e-6, reduced <= 1e-6)
    # Where the loop's own modes lead, both give its growth.
    assert reduced[1] == pytest.approx(full[1], rel=1e-3)


def test_margins_are_the_latency_at_which_the_loop_is_lost(model):
    out = core_sweep(model, "reduced", margin=(0.05, 0.0015))
    margin = out["margin"]
    assert np.isnan(margin[1]) and np.all(margin[[0, 2, 3]] > 0.005)
    # The single-configuration loop loses the S just beyond its margin and holds it just within.
    plant = Plant.at(model, *CONFIGURATIONS[0])
    lp = Loop(design(plant), kalman(plant))
    assert lp.growth(0.01 + margin[0] - 0.002) < 1e-6 < lp.growth(0.01 + margin[0] + 0.004)


def test_bad_loops_are_refused_by_name(model):
    with pytest.raises(ValueError, match="resolution"):
        core_sweep(model, "reduced", margin=(0.01, 0.02))
    with pytest.raises(ValueError, match="check"):
        core_sweep(model, "neither")
    with pytest.raises(ValueError, match="rate"):
        model._core.held_sweep(CONFIGURATIONS, -1.0, 0.01, (1e-3, 2e-3, 0.3, 2e-3), [0.5], (2e-4, 1e-5, 0.05), "reduced", None)
    with pytest.raises(ValueError, match="vertical"):
        model._core.held_sweep(CONFIGURATIONS, 200.0, 0.01, (1e-3, 2e-3, 0.3, -1.0), [0.5], (2e-4, 1e-5, 0.05), "reduced", None)
    out = core_sweep(model, "reduced", configurations=np.array([[11.0, 1.0, 1.5]]))
    assert np.isnan(out["growth"][0]) and "c" in out["failures"][0]
    atlas = rotchain.sweep(model, [11.0], [1.0], [0.6], progress=False)
    with pytest.raises(ValueError, match="markers"):
        held_atlas(atlas, markers=Markers.even(11), progress=False)
    with pytest.raises(ValueError, match="check"):
        held_atlas(atlas, check="partial", progress=False)


def test_the_atlas_carries_the_closed_loop_beside_the_open_loop(model, tmp_path):
    from rotchain import plots

    atlas = rotchain.sweep(model, [3.0, 11.0], [1.0, 2.0], [0.3, 0.6, 0.99], progress=False)
    with pytest.raises(ValueError, match="no closed-loop verdicts"):
        atlas.held
    held = held_atlas(atlas, margins=True, progress=False)
    s = (1, 0, 1)
    # The S grows alone and is held, with room for more latency.
    assert not held.stable[s] and held.held[s] and held.delay_margin[s] > 0.005
    assert held.held.sum() > held.stable.sum() and np.array_equal(held.lambda_max, atlas.lambda_max)
    # The S's growing mode as the Python stage's modal reach finds it; none where the chain is stable alone.
    from rotchain.control.controllability import modal_reach

    plant = Plant.at(model, 11.0, 1.0, 0.6)
    reach = min(m.gain for m in modal_reach(plant, slower_than=design(plant).reduced.cutoff) if m.growth > 0)
    assert held.input_gain[s] == pytest.approx(reach, rel=1e-4) and np.all(np.isinf(held.input_gain[held.stable]))
    assert held.metadata["closed_loop"]["links"] == 10 and held.metadata["closed_loop"]["failed"] == 0
    for name in ("held.h5", "held.npz"):
        held.save(tmp_path / name)
        again = rotchain.Atlas.load(tmp_path / name)
        assert np.array_equal(again.closed_loop_growth, held.closed_loop_growth) and np.array_equal(again.held, held.held)
    assert "held" in held.summary()
    assert plots.held_region(held, str(tmp_path / "held.png")).endswith("held.png")
