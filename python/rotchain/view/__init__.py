"""The view: runs, plans, the arm and the atlas in 3-D, as one self-contained HTML page
that any browser opens offline (the ``view`` extra, plotly), and a frame as a still PNG
(matplotlib) (``docs/view.md``).

>>> import rotchain, rotchain.view
>>> q = rotchain.Chain().configuration(3.0, 2.0, 0.3)
>>> hold = rotchain.Manipulator().time_parameterise([q.controls] * 2, hold=[1.0, 0.0])
>>> sim = rotchain.simulate(rotchain.LumpedModel(rotchain.Chain(), links=10), q, hold)
>>> view = rotchain.view.scene(sim)
>>> view.decimation(), view.colour_title
('26 of 101 frames (one in 4)', 'tension (N)')
"""

from .atlas_view import atlas_figure, write_atlas_html, write_atlas_png
from .page import figure, write_html
from .scene import COLOURS, FPS, MAX_FRAMES, Scene, Track
from .sources import read, scene
from .still import write_png

__all__ = ["COLOURS", "FPS", "MAX_FRAMES", "Scene", "Track", "atlas_figure", "figure", "read", "scene", "write_atlas_html", "write_atlas_png", "write_html", "write_png"]
