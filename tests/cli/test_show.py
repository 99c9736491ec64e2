"""``rotchain show``: a run's page and still, an atlas's page with a plan, several runs,
and the errors of what it cannot show."""

import numpy as np
import pytest

import rotchain
from rotchain.cli import main

pytest.importorskip("plotly")


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    folder = tmp_path_factory.mktemp("show")
    model = rotchain.LumpedModel(rotchain.Chain(), links=10)
    q = rotchain.Chain().configuration(3.0, 2.0, 0.3)
    waypoints = [(3.0, 2.0, 0.3), (3.5, 2.2, 0.45)]
    trajectory = rotchain.quasi_static_trajectory(model, rotchain.Manipulator(), waypoints, hold=[0.0, 1.0])
    rotchain.Plan(waypoints, [1], [0.0], trajectory, None, model=model.to_metadata()).save(folder / "plan.json")
    rotchain.simulate(model, q, trajectory, output_dt=0.02).save(folder / "run.npz")
    rotchain.sweep(model, np.linspace(1, 40, 5), np.linspace(0.5, 21, 4), np.linspace(0.01, 0.99, 4), progress=False).save(folder / "atlas.h5")
    return folder


def test_a_run_becomes_a_page_and_a_still(files, capsys):
    page, still = files / "view.html", files / "frame.png"
    assert main(["show", str(files / "run.npz"), "-o", str(page), "--png", str(still), "--time", "1.0"]) == 0
    out = capsys.readouterr().out
    assert "1 run over" in out and f"written: {page}" in out
    assert page.stat().st_size > 3e6 and still.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_runs_overlay_and_an_atlas_shows_a_plans_path(files, capsys):
    assert main(["show", str(files / "run.npz"), str(files / "run.npz"), "--side-by-side", "-o", str(files / "two.html")]) == 0
    assert "2 runs over" in capsys.readouterr().out
    still = files / "cube.png"
    assert main(["show", str(files / "atlas.h5"), str(files / "plan.json"), "-o", str(files / "atlas.html"), "--png", str(still)]) == 0
    assert "in 3-D with the plan's path" in capsys.readouterr().out and still.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("argv, message", [
    (["notes.txt"], "does not exist"),
    (["run.npz", "--time", "9"], "time = 9 s is outside the run, which goes from 0 to"),
    (["atlas.h5", "--time", "1"], "an atlas's page has no frames in time"),
    (["run.npz", "--colour", "distance"], "colour it by 'tension'"),
    (["atlas.h5", "atlas.h5"], "an atlas is shown alone or with one plan"),
])
def test_what_cannot_be_shown_is_a_clear_error(files, capsys, argv, message):
    paths = [str(files / a) if a.endswith((".npz", ".h5", ".txt")) else a for a in argv]
    assert main(["show", *paths, "-o", str(files / "bad.html")]) == 2
    assert message in capsys.readouterr().err


def test_an_ensemble_is_drawn_side_by_side(files, capsys):
    page = files / "ensemble.html"
    assert main(["simulate", str(files / "plan.json"), "--runs", "3", "--uncertainty", "default", "-o", str(files / "ens.npz"), "--view", str(page)]) == 0
    out = capsys.readouterr().out
    assert f"written: {page} (3 runs side by side over the goal" in out and page.stat().st_size > 3e6
    assert main(["simulate", str(files / "plan.json"), "--view", str(page)]) == 2
    assert "--view draws the runs of an ensemble" in capsys.readouterr().err
