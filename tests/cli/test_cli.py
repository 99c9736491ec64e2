"""The command line: the shapes job, its errors, and ``python -m rotchain``."""

import re
import subprocess
import sys

import numpy as np
import pytest

from rotchain.cli import main
from rotchain.planning.plans import Plan


def test_shapes_prints_a_table_and_writes_a_figure(tmp_path, capsys):
    out = tmp_path / "figs" / "shapes.png"
    assert main(["shapes", "--modes", "3", "-o", str(out)]) == 0
    text = capsys.readouterr().out
    assert "crossings" in text and "omega[rad/s]" in text
    rows = [line.split() for line in text.splitlines() if line.strip()[:1].isdigit()]
    assert [int(r[0]) for r in rows] == [0, 1, 2]
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_bad_option_is_a_clear_error(tmp_path, capsys):
    assert main(["shapes", "--c", "1.5", "-o", str(tmp_path / "x.png")]) == 2
    assert "c = 1.5 is outside its allowed range (0, 1)" in capsys.readouterr().err


def test_python_dash_m(tmp_path):
    r = subprocess.run([sys.executable, "-m", "rotchain", "--version"], capture_output=True, text=True)
    assert r.returncode == 0 and r.stdout.startswith("rotchain ")


def test_atlas_writes_the_file_the_figures_and_a_summary(tmp_path, capsys):
    import rotchain

    out, figs = tmp_path / "atlas.h5", tmp_path / "figs"
    args = ["atlas", "--grid", "5", "4", "4", "--links", "6", "--convergence", "8", "--quiet", "-o", str(out), "--figures", str(figs)]
    assert main(args) == 0
    text = capsys.readouterr().out
    assert "grid 5 x 4 x 4 = 80 configurations" in text and "6 links" in text and "recomputed with 12 links" in text
    atlas = rotchain.Atlas.load(out)
    assert atlas.shape == (5, 4, 4) and atlas.metadata["links"] == 6
    assert sorted(p.name for p in figs.iterdir()) == ["fold_regions.png", "lambda_slices.png", "stable_region.png", "stable_shapes.png"]


def test_atlas_presets_and_errors(tmp_path, capsys):
    from rotchain.cli.presets import PRESETS

    assert PRESETS["paper"]["grid"] == (50, 50, 50) and PRESETS["paper"]["links"] == 10
    assert main(["atlas", "-o", str(tmp_path / "atlas.txt")]) == 2
    assert "must end in" in capsys.readouterr().err
    assert main(["atlas", "-o", str(tmp_path / "no" / "atlas.h5")]) == 2
    assert "not a writable directory" in capsys.readouterr().err
    assert main(["atlas", "--grid", "3", "3", "3", "--c", "0.1", "1.0", "--quiet", "-o", str(tmp_path / "a.h5")]) == 2
    assert "c grid" in capsys.readouterr().err


def test_a_converged_atlas_from_the_command_line(tmp_path, capsys):
    import rotchain

    out = tmp_path / "conv.h5"
    assert main(["atlas", "--grid", "2", "2", "2", "--Lbar", "3", "12", "--Tbar", "0.42", "2", "--c", "0.15", "0.3",
                 "--links", "10", "--converge", "--max-links", "40", "--quiet", "-o", str(out)]) == 0
    assert "links doubled per configuration from 10 up to 40" in capsys.readouterr().out
    atlas = rotchain.Atlas.load(out)
    assert atlas.metadata["convergence"] is None and atlas.links.max() <= 40
    assert main(["atlas", "--grid", "2", "2", "2", "--links", "20", "--converge", "--max-links", "10", "--quiet", "-o", str(out)]) == 2
    assert "max_links" in capsys.readouterr().err
    assert main(["atlas", "--grid", "2", "2", "2", "--converge", "--max-links", "60", "--quiet", "-o", str(out)]) == 2
    assert "power of two" in capsys.readouterr().err
    # The default preset is converged, with rods, on a small grid of its cube.
    assert main(["atlas", "--grid", "2", "2", "2", "--quiet", "-o", str(out)]) == 0
    atlas = rotchain.Atlas.load(out)
    assert atlas.links.min() >= 10 and atlas.links.max() <= 640
    assert (atlas.metadata["converge"]["min_links"], atlas.metadata["converge"]["max_links"], atlas.metadata["mass"]) == (5, 640, "rods")
    # --links asks for that start, --min-links for another.
    assert main(["atlas", "--grid", "2", "2", "2", "--links", "20", "--min-links", "10", "--max-links", "40", "--quiet", "-o", str(out)]) == 0
    atlas = rotchain.Atlas.load(out)
    assert (atlas.metadata["links"], atlas.metadata["converge"]["min_links"], atlas.metadata["converge"]["max_links"]) == (20, 10, 40)
    assert main(["atlas", "--grid", "2", "2", "2", "--links", "20", "--min-links", "15", "--quiet", "-o", str(out)]) == 2
    assert "min_links" in capsys.readouterr().err


def test_the_eigensolver_from_the_command_line(tmp_path, capsys):
    import rotchain

    args = ["atlas", "--grid", "3", "2", "3", "--Lbar", "3", "25", "--Tbar", "0.42", "8", "--c", "0.15", "0.8", "--links", "40", "--convergence", "0", "--quiet"]
    atlases = {}
    for solver in ("dense", "structured"):
        assert main([*args, "--eigensolver", solver, "-o", str(tmp_path / f"{solver}.h5")]) == 0
        atlases[solver] = rotchain.Atlas.load(tmp_path / f"{solver}.h5")
        assert atlases[solver].metadata["eigensolver"] == solver
    dense, fast = atlases["dense"].lambda_max, atlases["structured"].lambda_max
    assert np.abs(dense - fast).max() < 1e-6 and (dense > 0).any() and (dense <= 0).any()
    with pytest.raises(SystemExit):
        main([*args, "--eigensolver", "qr", "-o", str(tmp_path / "x.h5")])
    assert "--eigensolver: invalid choice: 'qr'" in capsys.readouterr().err


def test_plan_and_simulate_commands(paper_atlas, tmp_path, capsys, monkeypatch):
    import numpy as np

    paper_atlas.save(tmp_path / "atlas.h5")
    plan_file, figs = tmp_path / "plan.json", tmp_path / "figs"
    code = main(["plan", "--atlas", str(tmp_path / "atlas.h5"), "--goal", "lobes=1", "--robot", "paper",
                 "-o", str(plan_file), "--figures", str(figs)])
    text = capsys.readouterr().out
    assert code == 0, text
    assert "waypoint" in text and "duration" in text and "candidate legs checked" in text and plan_file.exists()
    # The run goes to run.npz unless -o says otherwise.
    monkeypatch.chdir(tmp_path)
    assert main(["simulate", str(plan_file), "--output-dt", "0.1", "--figures", str(figs)]) == 0
    text = capsys.readouterr().out
    assert "simulated" in text and "(rods, rotchain" in text and "planned crossings 0, lobes 1; simulated 0 crossings 1 lobes 100%; median distance" in text
    run = np.load(tmp_path / "run.npz")
    assert run["positions"].shape[1:] == (11, 3) and run["crossings"].shape == run["t"].shape == run["distance"].shape
    assert sorted(p.name for p in figs.iterdir()) == ["plan_controls.png", "plan_path.png", "simulation.gif", "simulation_modes.png", "simulation_shapes.png"]
    assert (figs / "simulation.gif").read_bytes()[:6] == b"GIF89a"
    # An ensemble over the model's uncertainty judges the final hold.
    assert main(["simulate", str(plan_file), "--output-dt", "0.1", "--runs", "2", "--uncertainty", "0.5", "-o", str(tmp_path / "u.npz")]) == 0
    text = capsys.readouterr().out
    assert "ensemble of 2 perturbed runs over the model's uncertainty at 0.5 times the default" in text and "settle in the goal" in text
    assert re.search(r"\d+% hold its mode", text)
    _robustness_through_the_command_line(plan_file, tmp_path, capsys, monkeypatch)
    # Beyond a fold: the reason, and the figure of the regions that shows it.
    beyond, figs = tmp_path / "p2.json", tmp_path / "figs2"
    code = main(["plan", "--atlas", str(tmp_path / "atlas.h5"), "--goal", "lobes=1", "--goal", "lobes=2", "-o", str(beyond), "--figures", str(figs)])
    text = capsys.readouterr().out
    assert code == 1 and "goal 2 is cut off from the start by folds" in text and not beyond.exists()
    assert [p.name for p in figs.iterdir()] == ["fold_regions.png"]


def _robustness_through_the_command_line(plan_file, tmp_path, capsys, monkeypatch):
    """``--robustness`` prints the curves, saves them beside the run and draws them; the
    ensembles themselves are tested in test_uncertainty.py, so here they are a stand-in."""
    import json

    import numpy as np

    from rotchain.simulation import robustness as rb

    seen = {}

    def stand_in(model, start, traj, goal, window, runs, **kwargs):
        seen.update(runs=runs, window=window, goal=goal)
        settled = np.ones((len(rb.CURVES), len(rb.SCALES)))
        settled[rb.CURVES.index("c_n"), 3] = 0.5
        return rb.Robustness(np.array(rb.SCALES), rb.CURVES, settled, np.zeros_like(settled), runs)

    monkeypatch.setattr(rb, "robustness", stand_in)
    figs = tmp_path / "figs_r"
    assert main(["simulate", str(plan_file), "--output-dt", "0.1", "--robustness", "--quiet", "-o", str(tmp_path / "r.npz"), "--figures", str(figs)]) == 0
    text = capsys.readouterr().out
    assert "first to break it: c_n alone at 2 times its default range" in text and seen["runs"] == 10 and seen["goal"] is not None
    assert json.loads((tmp_path / "r-robustness.json").read_text())["curves"][0] == "all" and (figs / "robustness.png").exists()


def test_simulate_rebuilds_the_model_a_plan_was_made_with(chain, tmp_path):
    """A plan over a rods atlas whose model is not the default in every field: the run that
    ``rotchain simulate plan.json`` makes is of exactly that model, link masses and
    eigensolver included."""
    import json

    import rotchain
    from rotchain.cli import parser
    from rotchain.cli.simulate import experiment
    from rotchain.planning.plans import FORMAT_VERSION

    made = rotchain.LumpedModel(chain, links=20, mass="rods", eigensolver="dense")
    atlas = rotchain.sweep(made, [10.75, 11.0], [0.05, 0.4], [0.01, 0.157], progress=False)
    p = rotchain.plan(atlas, (10.75, 0.05, 0.157), (11.0, 0.05, 0.01), rotchain.Manipulator.paper())
    assert p.found
    path = tmp_path / "plan.json"
    p.save(path)
    assert json.loads(path.read_text())["format_version"] == FORMAT_VERSION == 5
    model, start, _, _, _ = experiment(parser().parse_args(["simulate", str(path)]))
    assert repr(model) == repr(made) and model.mass == "rods" and model.eigensolver == "dense"
    assert tuple(start) == (10.75, 0.05, 0.157)
    # A plan of format 2 records no link masses or eigensolver: they rebuild as the defaults;
    # it calls the legs' largest lambda_max by their earlier name.
    doc = json.loads(path.read_text())
    doc["format_version"] = 2
    doc["edge_lambda"] = doc.pop("leg_lambda")
    for key in ("mass", "eigensolver"):
        del doc["model"][key]
    old = tmp_path / "plan2.json"
    old.write_text(json.dumps(doc))
    model, _, _, _, _ = experiment(parser().parse_args(["simulate", str(old)]))
    assert repr(model) == repr(rotchain.LumpedModel(chain, links=20, mass="points", eigensolver="auto"))
    assert rotchain.Plan.load(old).leg_lambda == p.leg_lambda


def test_plan_command_errors(tmp_path, capsys):
    assert main(["plan", "--atlas", str(tmp_path / "none.h5"), "--goal", "lobes=1", "-o", str(tmp_path / "p.json")]) == 2
    assert "no atlas file" in capsys.readouterr().err
    assert main(["plan", "--atlas", str(tmp_path / "none.h5"), "--goal", "lobes=one", "-o", str(tmp_path / "p.json")]) == 2
    assert main(["simulate", str(tmp_path / "missing.json"), "-o", str(tmp_path / "r.npz")]) == 2
    assert "not a readable plan" in capsys.readouterr().err
    assert main(["simulate", "-o", str(tmp_path / "r.npz")]) == 2
    assert "--paper-experiment" in capsys.readouterr().err
    assert main(["simulate", str(tmp_path / "missing.json"), "--paper-experiment", "-o", str(tmp_path / "r.npz")]) == 2
    assert "not both" in capsys.readouterr().err


def test_simulate_the_paper_experiment(tmp_path, capsys):
    import numpy as np

    assert main(["simulate", "--paper-experiment", "--links", "20", "--output-dt", "0.1", "-o", str(tmp_path / "run.npz"), "--mjcf", str(tmp_path / "chain.xml")]) == 0
    text = capsys.readouterr().out
    xml = (tmp_path / "chain.xml").read_text()
    assert xml.count('type="ball"') == 20 and xml.count("<key ") == 2751
    assert "simulated 55.0 s at 20 links (rods, rotchain" in text
    assert "hold at B, t = 10.0 to 15.0 s: simulated 0 crossings 1 lobes 100%" in text
    assert "hold at F, t = 50.0 to 55.0 s: planned crossings 1, lobes 2" in text
    run = np.load(tmp_path / "run.npz")
    assert run["positions"].shape == (551, 21, 3) and "distance" not in run


def test_dynamic_planning_refuses_an_atlas_of_10_links(paper_atlas, tmp_path, capsys):
    paper_atlas.save(tmp_path / "atlas.h5")
    code = main(["plan", "--atlas", str(tmp_path / "atlas.h5"), "--goal", "lobes=1", "--goal", "lobes=2", "--dynamic", "-o", str(tmp_path / "p.json")])
    assert code == 2 and "at least 20 links" in capsys.readouterr().err


def test_modes_command(chain, tmp_path, capsys):
    import json

    import rotchain

    atlas = rotchain.sweep(rotchain.LumpedModel(chain, links=20), np.linspace(1, 40, 12), np.linspace(0.42, 21, 12), np.linspace(0.01, 0.999, 12), progress=False)
    atlas.save(tmp_path / "atlas.h5")
    args = ["modes", "--atlas", str(tmp_path / "atlas.h5"), "--quiet", "-o", str(tmp_path / "modes.json")]
    assert main([*args, "--mode", "0"]) == 0
    text = capsys.readouterr().out
    assert "1 (0 crossings)" in text and "yes" in text
    doc = json.loads((tmp_path / "modes.json").read_text())
    row = doc["modes"][0]
    assert doc["format"] == "rotchain-modes" and row["crossings"] == 0 and row["found"] and row["duration"] > 0 and row["usable"] > 0
    held = ", ".join(str(k) for k in np.unique(atlas.crossings))
    assert main([*args, "--mode", "9"]) == 2
    assert f"it holds crossings {held}" in capsys.readouterr().err


def _outside(kind):
    """A value outside the range of a numeric option's type."""
    if kind.lo is not None:
        return kind.lo if kind.lo_open else kind.lo - 1
    if kind.hi is not None:
        return kind.hi if kind.hi_open else kind.hi + 1
    return float("inf")


def test_every_numeric_option_refuses_a_value_outside_its_range(capsys):
    from rotchain.cli import parser, subcommands
    from rotchain.cli.arguments import Ranged

    checked = 0
    for name, sub in subcommands(parser()).items():
        # The required options, which parsing asks for before the ranges are checked.
        required = [arg for a in sub._actions if a.required and a.option_strings for arg in (a.option_strings[-1], "x")]
        for action in sub._actions:
            if not action.option_strings or action.nargs == 0 or action.type is None:
                continue
            assert isinstance(action.type, Ranged), f"rotchain {name} {action.option_strings[-1]} has no allowed range"
            value = _outside(action.type)
            values = [str(value)] * (action.nargs if isinstance(action.nargs, int) else 1)
            assert main([name, *required, action.option_strings[-1], *values]) != 0
            err = capsys.readouterr().err
            assert f"{action.option_strings[-1]} = {action.type.kind(value)} is outside its allowed range {action.type.text}" in err, err
            checked += 1
    assert checked >= 30


def test_arm_robot_names_the_arm_that_executes_the_plan(tmp_path, capsys):
    # Refused before the plan is read: the robots of `rotchain plan` without joints, a name
    # of none, and an arm named twice.
    plan = str(tmp_path / "plan.json")
    for robot in ("paper", "free"):
        assert main(["arm", plan, "--robot", robot]) == 2
        err = capsys.readouterr().err
        assert f"--robot {robot} is not an arm" in err and "vs060" in err and "--urdf" in err
    assert main(["arm", plan, "--robot", "ur5"]) == 2
    assert "--robot 'ur5' is no robot described in the package" in capsys.readouterr().err
    assert main(["arm", plan, "--robot", "vs060", "--urdf", str(tmp_path / "arm.urdf"), "--tip", "J6"]) == 2
    assert "not both" in capsys.readouterr().err


def test_arm_robot_vs060_is_the_package_arm():
    pytest.importorskip("pinocchio")
    from rotchain.cli.presets import ARMS, ROBOTS, arm

    assert set(ARMS) <= set(ROBOTS)
    made = arm("vs060", (0.0, 0.0, 0.08), 0.2)
    assert made.dof == 6 and np.allclose(made.tool, (0.0, 0.0, 0.08))


def test_control_command(tmp_path, capsys):
    from rotchain.control.export import load

    out = tmp_path / "controller.json"
    assert main(["control", "--links", "10", "--markers", "3", "-o", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "10 links (rods)" in printed and "growing mode 0.2726" in printed and "closed loop at 200 Hz, 10 ms, 3 markers" in printed
    exported = load(out)
    assert exported.model["links"] == 10 and exported.arc_length.tolist() == [0.25, 0.5, 0.75]
    assert main(["control", "--links", "10", "--rate", "0", "-o", str(out)]) == 2
    assert "--rate = 0.0 is outside its allowed range" in capsys.readouterr().err
    assert main(["control", "--links", "10", "--markers", "11", "-o", str(out)]) == 2
    assert "markers = 11 is outside its allowed range [1, 10]" in capsys.readouterr().err
    # A configuration stable alone has no growing mode to report, and is held all the same.
    assert main(["control", "--links", "10", "--Lbar", "3", "--Tbar", "2", "--c", "0.99", "-o", str(out)]) == 0
    assert "growing mode" not in capsys.readouterr().out
    # Held in simulation over the uncertainty: with the loop in both runs, without it in neither.
    assert main(["control", "--links", "10", "--hold", "3", "--runs", "2", "-o", str(out)]) == 0
    assert "held 3 s in 2 of 2 runs over the model's uncertainty at 1 times the default, without the loop in 0" in capsys.readouterr().out


def test_simulate_holds_a_controller_files_configuration(tmp_path, capsys):
    controller = tmp_path / "controller.json"
    assert main(["control", "--links", "10", "-o", str(controller)]) == 0
    capsys.readouterr()
    out = tmp_path / "held.npz"
    assert main(["simulate", "--controller", str(controller), "--hold", "3", "--runs", "2", "--uncertainty", "default", "-o", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "held 3 s at (11.0, 1.0, 0.6) (10 links, rotchain): held;" in printed and "held in 2 of 2 runs" in printed
    saved = np.load(out)
    assert saved["positions"].shape == (151, 11, 3) and np.isnan(saved["lost"]) and saved["command"].shape == (600, 3)
    assert main(["simulate", "--controller", str(controller), "--paper-experiment", "-o", str(out)]) == 2
    assert "one of them" in capsys.readouterr().err
    pytest.importorskip("pinocchio")
    assert main(["simulate", "--controller", str(controller), "--hold", "2", "--arm", "vs060", "-o", str(out)]) == 0
    assert "the vs060 follows the corrected path within its limits" in capsys.readouterr().out
    pytest.importorskip("mujoco")
    assert main(["simulate", "--controller", str(controller), "--hold", "2", "--engine", "mujoco", "--arm", "vs060", "-o", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "(10 links, mujoco, through the vs060): held;" in printed and "the joints within their limits" in printed


def test_control_over_an_atlas(tmp_path, capsys):
    import rotchain

    model = rotchain.LumpedModel(rotchain.Chain(), links=10, mass="rods")
    rotchain.sweep(model, [3.0, 11.0], [1.0], [0.6], progress=False).save(tmp_path / "atlas.h5")
    out = tmp_path / "held.h5"
    assert main(["control", "--atlas", str(tmp_path / "atlas.h5"), "--quiet", "-o", str(out), "--figures", str(tmp_path / "figs")]) == 0
    printed = capsys.readouterr().out
    assert "stable: 50.0% of the grid, held by the closed loop: 100.0%" in printed and (tmp_path / "figs" / "held_region.png").is_file()
    assert "0 configurations without one" in printed and rotchain.Atlas.load(out).held.all()


@pytest.fixture(scope="module")
def feedback_plan(tmp_path_factory):
    """A closed-loop atlas round the S and the directory it is in."""
    import rotchain
    from rotchain.control.held_atlas import held_atlas

    where = tmp_path_factory.mktemp("feedback")
    model = rotchain.LumpedModel(rotchain.Chain(), links=10, mass="rods")
    atlas = held_atlas(rotchain.sweep(model, np.linspace(10.0, 11.0, 3), np.linspace(0.8, 1.0, 3), [0.55, 0.6], progress=False), progress=False)
    atlas.save(where / "cl.h5")
    return where


def test_plan_with_feedback_walks_through_the_s_and_simulate_runs_it_with_its_loops(feedback_plan, capsys):
    """``rotchain plan --feedback`` over a closed-loop atlas into the S, unstable alone, and
    ``rotchain simulate`` on the plan with its gain schedule's loops closed."""
    where = feedback_plan
    plan = where / "s.json"
    assert main(["plan", "--atlas", str(where / "cl.h5"), "--feedback", "--start", "10,0.8,0.55", "--goal", "11,1.0,0.6", "--hold", "2", "-o", str(plan), "--figures", str(where)]) == 0
    text = capsys.readouterr().out
    assert re.search(r"samples held by \d+ loops \(200 Hz, 10 ms, 5 markers\)", text) and (where / "plan_path.png").exists()
    assert main(["simulate", str(plan), "--links", "20", "--runs", "2", "--uncertainty", "1", "-o", str(where / "run.npz")]) == 0
    text = capsys.readouterr().out
    assert "20 links in rotchain: ends in the goal mode, held" in text and "of 2 runs in rotchain over the uncertainty end in the goal mode, held" in text
    two = where / "two.json"
    assert main(["plan", "--atlas", str(where / "cl.h5"), "--feedback", "--start", "10,0.8,0.55", "--goal", "10,1.0,0.55", "--goal", "11,1.0,0.6", "-o", str(two)]) == 0
    assert "holds 5 s at the last goal" in capsys.readouterr().out
    p = Plan.load(two)
    assert [p.waypoints[k] for k in p.goals] == [(10.0, 1.0, 0.55), (11.0, 1.0, 0.6)]


def test_simulate_runs_a_feedback_plan_with_its_loops_closed_in_mujoco(feedback_plan, capsys):
    pytest.importorskip("mujoco")
    where = feedback_plan
    plan = where / "s_mujoco.json"
    assert main(["plan", "--atlas", str(where / "cl.h5"), "--feedback", "--start", "10,0.8,0.55", "--goal", "11,1.0,0.6", "--hold", "2", "-o", str(plan)]) == 0
    capsys.readouterr()
    assert main(["simulate", str(plan), "--links", "20", "--engine", "mujoco", "-o", str(where / "run_mujoco.npz")]) == 0
    assert "20 links in mujoco: ends in the goal mode, held" in capsys.readouterr().out


def test_simulate_draws_a_feedback_plans_robustness_with_its_loops_closed(feedback_plan, capsys):
    import json

    where = feedback_plan
    plan = where / "s_robust.json"
    assert main(["plan", "--atlas", str(where / "cl.h5"), "--feedback", "--start", "10,0.8,0.55", "--goal", "11,1.0,0.6", "--hold", "2", "-o", str(plan)]) == 0
    capsys.readouterr()
    out = where / "robust.npz"
    assert main(["simulate", str(plan), "--links", "20", "--robustness", "--runs", "2", "--quiet", "-o", str(out), "--figures", str(where / "robust")]) == 0
    text = capsys.readouterr().out
    assert "robustness with the loops closed" in text and "by the camera's latency and rate" in text
    from rotchain.simulation.robustness import Robustness

    curves = Robustness.load(where / "robust-robustness.json")
    assert curves.runs == 2 and curves.settled.shape[1] == 4
    sensing = json.loads((where / "robust-sensing.json").read_text())
    assert sensing["design"] == {"rate": 200.0, "latency": 0.01} and len(sensing["latency"]["held"]) == 6
    assert (where / "robust" / "robustness.png").is_file() and (where / "robust" / "sensing.png").is_file()
