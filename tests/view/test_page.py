"""The page and the still without a browser: one file with plotly inside and nothing to
fetch, a frame per scene frame with its caption, the atlas's surfaces by mode, the PNG."""

import json
import re

import numpy as np
import pytest

import rotchain
from rotchain.view import scene
from rotchain.view.page import NAMES, figure, write_html
from rotchain.view.still import write_png

pytest.importorskip("plotly")


def test_the_page_is_one_file_that_fetches_nothing(tmp_path, held_run):
    path = write_html(scene(held_run), tmp_path / "view.html")
    text = open(path).read()
    assert "Plotly" in text and len(text) > 3e6
    assert not re.search(r"<script[^>]+src=", text) and not re.search(r"<link[^>]+href=\"http", text)
    # The player knows the frames' times.
    times = json.loads(re.search(r"times = (\[[^\]]*\])", text).group(1))
    assert np.allclose(times, scene(held_run).t, atol=1e-6)


def test_each_frame_carries_its_shapes_and_its_caption(held_run):
    s = scene(held_run)
    fig = figure(s)
    names = [t["name"] for t in fig["data"]]
    assert names[:2] == [NAMES["axis"], NAMES["fixed_end"]] and {"chain", NAMES["markers"], NAMES["circle"]} <= set(names)
    frames = fig["frames"]
    assert len(frames) == len(s.t) and frames[7]["layout"]["title"]["text"] == s.captions()[7]
    assert np.allclose(frames[7]["data"][0]["z"], s.tracks[0].nodes[7, :, 2], atol=1e-6)
    assert [names[k] for k in frames[7]["traces"]] == [t["name"] for t in frames[7]["data"]]
    layout = fig["layout"]
    assert len(layout["sliders"][0]["steps"]) == len(s.t)
    # Play and Pause are the page's player's: plotly's own animation would slow down
    # where a frame takes longer to draw than its time.
    assert [(b["label"], b["method"]) for b in layout["updatemenus"][0]["buttons"]] == [("Play", "skip"), ("Pause", "skip")]


def test_the_atlas_page_has_a_surface_per_mode_the_plans_path_and_a_slice_per_lbar(plan):
    from rotchain.view.atlas_view import atlas_figure

    model = rotchain.LumpedModel(rotchain.Chain(), links=10)
    atlas = rotchain.sweep(model, np.linspace(1, 40, 8), np.linspace(0.5, 21, 6), np.linspace(0.01, 0.99, 6), progress=False)
    fig = atlas_figure(atlas, plan)
    modes = {int(k) for k in np.unique(atlas.crossings[atlas.stable])}
    assert {t.name for t in fig.data if t.type == "isosurface"} == {f"stable, open loop: {k} crossings" for k in modes}
    assert "plan" in [t.name for t in fig.data] and len(fig.frames) == 8


def test_a_still_is_a_png_of_the_frame_asked_for(tmp_path, held_run):
    from PIL import Image

    s = scene(held_run)
    a, b = write_png(s, tmp_path / "a.png", 0.0), write_png(s, tmp_path / "b.png", 2.0)
    pixels = [np.asarray(Image.open(p).convert("RGB"), dtype=int) for p in (a, b)]
    assert pixels[0].shape == pixels[1].shape and (pixels[0] != pixels[1]).any()
    with pytest.raises(ValueError, match="outside the run"):
        write_png(s, tmp_path / "c.png", -1.0)
