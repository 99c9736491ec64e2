"""The view: runs, plans, the arm and the atlas in 3-D, as one self-contained HTML file
that a browser opens offline (the ``view`` extra, plotly) or as a still PNG (matplotlib)
(``docs/view.md``)."""

from .scene import COLOURS, FPS, MAX_FRAMES, Scene, Track
from .sources import read, scene

__all__ = ["COLOURS", "FPS", "MAX_FRAMES", "Scene", "Track", "read", "scene"]
