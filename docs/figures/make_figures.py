"""Draws the WebP figures of the docs and the README into this directory (all but the
animation, paper_experiment.gif), with rotchain's own plotting functions: the ones
`rotchain atlas`, `rotchain shapes` and `rotchain simulate` use. WebP keeps the
repository small.

    python docs/figures/make_figures.py            # about 1 to 3 minutes on 2 cores

The atlas is the default one (`rotchain atlas`), with its closed loop for the region the
robot holds (`rotchain control --atlas`); the simulation the paper's experiment at
40 rod links (`rotchain simulate --paper-experiment`).
"""

import pathlib
import sys

import rotchain
from rotchain import plots
from rotchain.cli import main
from rotchain.control.held_atlas import held_atlas
from rotchain.kinematics.modes import first_modes
from rotchain.simulation.paper import paper_holds

HERE = pathlib.Path(__file__).resolve().parent


def shapes(chain):
    modes = first_modes(chain, modes=4)
    lumped = [rotchain.LumpedModel(chain, links=10).equilibrium(q.Lbar, q.Tbar, q.c) for q in modes]
    plots.shapes(modes, HERE / "shapes.webp", lumped=lumped)


def paper_experiment(chain):
    model = rotchain.LumpedModel(chain, links=40)
    traj = rotchain.paper_experiment()
    sim = rotchain.simulate(model, rotchain.paper_start(chain), traj, output_dt=0.05)
    holds = [h.start for h in paper_holds(chain)]
    plots.simulation_modes(sim, HERE / "paper_experiment_modes.webp", holds)


def atlas_figures(chain, path):
    if not path.exists():
        main(["atlas", "-o", str(path), "--quiet"])
    atlas = rotchain.Atlas.load(path)
    plots.stable_region(atlas, HERE / "stable_region.webp")
    plots.lambda_slices(atlas, HERE / "lambda_slices.webp")
    plots.fold_regions(atlas, HERE / "fold_regions.webp")
    plots.stable_shapes(atlas, chain, HERE / "stable_shapes.webp")
    plots.held_region(held_atlas(atlas, progress=False), str(HERE / "held_region.webp"))


if __name__ == "__main__":
    chain = rotchain.Chain()
    shapes(chain)
    paper_experiment(chain)
    atlas_figures(chain, pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "atlas.h5"))
