"""The page in a real browser: headless Chromium (Debian's package) driven by Playwright,
offline, finds the scene's objects, moves the slider, plays, and its pixels change
between two times. Skipped where Playwright or Chromium is not installed."""

import shutil

import numpy as np
import pytest

from rotchain.view import scene
from rotchain.view.page import NAMES, write_html

sync_api = pytest.importorskip("playwright.sync_api")
CHROMIUM = next((p for p in map(shutil.which, ("chromium", "chromium-browser", "google-chrome")) if p), None)
pytestmark = pytest.mark.skipif(CHROMIUM is None, reason="no Chromium installed (apt-get install chromium)")

PLOT = "document.querySelector('.js-plotly-plot')"


@pytest.fixture(scope="module")
def page(tmp_path_factory, held_run, plan, joints):
    folder = tmp_path_factory.mktemp("page")
    paths = write_html(scene(held_run), folder / "held.html"), write_html(scene(plan, joints=joints), folder / "arm.html")
    with sync_api.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=["--use-angle=swiftshader", "--enable-unsafe-swiftshader"])
        context = browser.new_context(offline=True, viewport={"width": 1100, "height": 800})
        tab = context.new_page()

        def open_page(k):
            tab.goto(f"file://{paths[k]}")
            tab.wait_for_function(f"{PLOT} && {PLOT}._fullLayout && {PLOT}._fullLayout.scene")
            tab.wait_for_timeout(300)
            return tab

        yield open_page
        browser.close()


def _state(tab):
    return tab.evaluate(f"[{PLOT}._fullLayout.sliders[0].active, {PLOT}._fullLayout.title.text]")


def test_the_scene_has_its_objects(page, joints):
    tab = page(0)
    names = tab.evaluate(f"{PLOT}.data.map(d => d.name)")
    assert {NAMES["axis"], NAMES["fixed_end"], "chain", NAMES["markers"], NAMES["circle"]} <= set(names)
    assert NAMES["arm"] in page(1).evaluate(f"{PLOT}.data.map(d => d.name)")


def test_the_slider_moves_the_chain_and_the_pixels_change(page):
    tab = page(0)
    before, caption = _state(tab)
    first = tab.screenshot()
    rail = tab.locator(".slider-rail-rect").bounding_box()
    tab.mouse.click(rail["x"] + 0.8 * rail["width"], rail["y"] + rail["height"] / 2)
    tab.wait_for_timeout(500)
    after, later = _state(tab)
    assert after > before and later != caption and later.startswith("t = ")
    from io import BytesIO

    from PIL import Image

    a, b = (np.asarray(Image.open(BytesIO(x)).convert("RGB"), dtype=int) for x in (first, tab.screenshot()))
    assert (np.abs(a - b).sum(axis=-1) > 30).mean() > 1e-3


def test_play_runs_the_frames_no_faster_than_real_time_and_pause_stops_them(page):
    tab = page(0)
    tab.get_by_text("Play", exact=True).click()
    tab.wait_for_timeout(800)
    tab.get_by_text("Pause", exact=True).click()
    stopped = tab.evaluate(f"{PLOT}._fullLayout.title.text")
    tab.wait_for_timeout(500)
    t = float(stopped.split(" s ")[0].removeprefix("t = "))
    assert 0.0 < t <= 0.8 + 0.3 and tab.evaluate(f"{PLOT}._fullLayout.title.text") == stopped
